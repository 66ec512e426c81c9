# Snakemake profile for SLURM clusters, for snakemake-executor-plugin-slurm 2.8.x.
#   .venv/bin/snakemake --profile workflow/profiles/slurm --configfile config.yaml
# Override per site on the command line, e.g.
#   --default-resources slurm_partition=<yours> slurm_account=<yours> runtime=60
# (a --default-resources given there replaces the whole list below, so repeat what you keep).
executor: slurm
jobs: 20                     # at most this many SLURM jobs queued/running at once
default-resources:
  # PLACEHOLDER: "debug" is the partition of the test harness (tests/slurm_cluster.py).
  # Set your cluster's partition here or override it as shown above.
  - slurm_partition=debug
  - runtime=30               # minutes of wall time per job (sbatch --time)
  - mem_mb=1000              # per job (sbatch --mem)
  - cpus_per_task=1
  # - slurm_account=<your account>   # without it the plugin guesses one via sacct
# params: a scene's share of the config (rule scene_config) re-runs its segments when it changes
rerun-triggers: [mtime, params]
latency-wait: 60             # seconds to wait for outputs to appear on a shared file system
retries: 0
# The plugin's default is sacct, which needs slurmdbd accounting; without it (as on the
# test harness) sacct fails and the status polling never ends. squeue works on any cluster
# whose MinJobAge is >= 3 x the status-check interval (defaults: 300 s vs 3 x 40 s); on a
# cluster with accounting, "sacct" is the more robust choice.
slurm-status-command: squeue
