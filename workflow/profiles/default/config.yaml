# Snakemake profile for one machine (README "Resources"):
#
#   snakemake --profile workflow/profiles/default study_youngs_modulus
#
# Two cores and the machine's memory less what the system and a shell need: Snakemake
# then never starts two jobs whose declared mem_mb (railvib.resources, from each job's
# sizes) add up to more, and a job that declares more than the whole runs alone. Set
# cores and mem_mb to your machine (`nproc`, `free -m`).
cores: 2
resources:
  mem_mb: 22000
rerun-incomplete: true
show-failed-logs: true
