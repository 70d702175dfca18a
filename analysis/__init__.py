"""granseg: analysis package."""
