# Snakemake profile for SLURM clusters, for snakemake-executor-plugin-slurm 2.8.x.
#   .venv/bin/snakemake --profile workflow/profiles/slurm --configfile config.yaml
# Override per site on the command line, e.g.
#   --default-resources slurm_partition=<yours> slurm_account=<yours> runtime=60
# (a --default-resources given there replaces the whole list below, so repeat what you keep).
executor: slurm
# At most this many SLURM jobs queued/running at once. A chain's segments run one after another,
# so a study can use at most one job per chain: config/paper.yaml has 280 chains (8 scenes x 20
# instances of the ramp, plus 2 scenes x 3 steady Gamma x 20), its 10x variant 2800. Below the
# number of chains the run is throttled here and not by the cluster; raise it for larger studies.
jobs: 300
default-resources:
  # PLACEHOLDER: "debug" is the partition of the test harness (tests/slurm_cluster.py).
  # Set your cluster's partition here or override it as shown above.
  - slurm_partition=debug
  # rules without their own: minutes of wall time (sbatch --time) and memory (sbatch --mem).
  # The engine segments set both from their predicted cost (workflow/rules/simulate.smk).
  - runtime=30
  - mem_mb=1000
  - cpus_per_task=1
  # - slurm_account=<your account>   # without it the plugin guesses one via sacct
# params: a scene's share of the config (rule scene_config) re-runs its segments when it changes
rerun-triggers: [mtime, params]
latency-wait: 60             # seconds to wait for outputs to appear on a shared file system
# A failed job (node failure, preemption, a runtime the prediction got wrong) is resubmitted
# twice; each attempt asks for attempt x the predicted runtime and +50 % memory (simulate.smk).
# A segment's transaction leaves nothing half-written, so a retry starts it clean.
retries: 2
# One failed chain must not stop the others from being submitted: the rest runs, the failure is
# reported at the end (and `tapcolumn status RUN` shows it while running).
keep-going: true
# The plugin's default is sacct, which needs slurmdbd accounting; without it (as on the test
# harness: AccountingStorageType=accounting_storage/none, tests/slurm_cluster.py) sacct fails
# and the status polling never ends, so the profile cannot leave the choice to the plugin and
# still pass tests/test_slurm.py. squeue works on any cluster whose MinJobAge is >= 3 x the
# status-check interval (defaults: 300 s vs 3 x 40 s); on a cluster with accounting, delete this
# line (or pass --slurm-status-command sacct): sacct also sees jobs squeue has forgotten.
slurm-status-command: squeue
