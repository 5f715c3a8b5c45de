# Snakemake profile for a SLURM cluster (Snakemake's own executor plugin,
# `python -m pip install -e ".[cluster]"`; README "Running on a cluster"):
#
#   snakemake --profile workflow/profiles/slurm study_youngs_modulus --configfile config/thesis.yaml
#
# Every job is one sbatch job on a compute node; the stage files under results/ are the
# only exchange between jobs, so results/, logs/ and .snakemake/ must be on a filesystem
# every node sees (the directory you run from), and every node must find the same
# environment (the venv or conda env on that shared filesystem: Snakemake starts each job
# with the Python that runs Snakemake).
executor: slurm
jobs: 50                      # jobs in flight (queued or running) at most
latency-wait: 60              # s to wait for an output to appear on the shared filesystem
retries: 1                    # a failed job is submitted once more (a node lost, a slow filesystem)
rerun-incomplete: true        # a job interrupted by the scheduler (time limit, preemption) reruns
keep-going: true              # the independent cases of a study go on when one fails
printshellcmds: false
show-failed-logs: true        # a failed job's log (logs/<rule>/<key>.log) printed on the head node

# What every job gets unless its rule declares more. The heavy rules declare threads,
# mem_mb and runtime (minutes) from the sizes of their own job (railvib.resources,
# workflow/rules/resources.smk): those win over these defaults. Your site's partition
# and account: set slurm_partition / slurm_account here (or pass
# --default-resources slurm_account=...).
default-resources:
  mem_mb: 2000
  runtime: 30                 # minutes
  # slurm_partition: "compute"
  # slurm_account: "myproject"

# Per rule: the light rules (tables, figures, indicators) in minutes and little memory;
# a site with a partition for large-memory nodes sends the dense-eigenproblem stages
# there (uncomment and name it).
set-resources:
  indicators:
    mem_mb: 1000
    runtime: 10
  study_indicators:
    mem_mb: 1000
    runtime: 10
  plot_mesh_study:
    mem_mb: 2000
    runtime: 10
  # boundary_damp_ground:
  #   slurm_partition: "bigmem"
  # couple_track:
  #   slurm_partition: "bigmem"

# Threads of the multi-threaded stages on a node (the classes of a layer run in that
# many processes, up to 8; the other stages' measured speed-up stops at 2 threads).
set-threads:
  layer_eigen: 8
  couple_ground: 2
  fix_ground: 2
  boundary_damp_ground: 2
  track_modes: 2
  couple_track: 2
