# Workflow profile for a SLURM cluster (snakemake-executor-plugin-slurm, pinned in pyproject.toml).
# Use: `make report PROFILE=slurm`, or `snakemake --workflow-profile workflow/profiles/slurm
# --configfile config/paper.yaml` from the login node (a shared file system is assumed).
#
# What the rules themselves request (from the config, so no number here repeats it):
#   simulate_mc, simulate_edmd, simulate_dem: runtime = the case's convergence.max_wall_s + margin,
#     longer at each retry (workflow/rules/common.smk, sim_runtime);
#   simulate_dem: dem.mpi_ranks SLURM tasks of dem.omp_threads CPUs each, on one node; with more
#     than one rank the job is an MPI job (resource `mpi`): the plugin runs its script in the batch
#     step (no srun around it) and the bundled MPICH's mpirun -np <mpi_ranks> starts the ranks on
#     the allocated node (the plugin clears the SLURM variables there, so hydra forks them locally).
# Site settings (account, partition, QoS) go on the command line or in a profile of your own:
#   --default-resources slurm_account=ACC slurm_partition=PART, or --slurm-qos QOS.
executor: slurm
jobs: 100
# the simulations resume from their run directory (restart files, checkpoints), so a job killed
# by a time limit or a node failure continues where it stopped when retried
retries: 2
latency-wait: 60
rerun-incomplete: true
printshellcmds: true
# squeue needs no accounting database (sacct does); the plugin falls back to sacct when the
# cluster's MinJobAge is below 3 x slurm-init-seconds-before-status-checks
slurm-status-command: squeue
slurm-init-seconds-before-status-checks: 40
slurm-logdir: logs/slurm

# mem_mb and runtime (minutes) of every job, doubled and tripled on the retries; the short
# post-processing jobs need about 350 MB and under a minute on the default config
default-resources:
  mem_mb: 2000 * attempt
  runtime: 30 * attempt

set-resources:
  simulate_mc:
    mem_mb: 2000 * attempt
  simulate_edmd:
    mem_mb: 2000 * attempt
  simulate_dem:
    mem_mb_per_cpu: 1000 * attempt
  # binning reads every frame of a case at once
  bin_profiles:
    mem_mb: 4000 * attempt
  widom:
    mem_mb: 4000 * attempt
  dynamics:
    mem_mb: 4000 * attempt
