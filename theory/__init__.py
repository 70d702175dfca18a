"""granseg: theory package."""
