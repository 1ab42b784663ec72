# Snakemake (8 or 9) executor profile for a SLURM cluster: an example to copy and adapt.
# Needs the SLURM executor plugin beside snakemake on the submit host:
#   pip install snakemake-executor-plugin-slurm
# Run from the repository root, on a file system the compute nodes share:
#   snakemake -s workflow/Snakefile --configfile workflow/config.yaml --profile workflow/profiles/slurm
# Any key here is a snakemake command-line option (--jobs, --latency-wait, ...);
# one given on the command line wins.
executor: slurm
jobs: 100                # SLURM jobs queued or running at once
latency-wait: 60         # seconds to wait for a job's outputs to show up on the shared file system
retries: 1               # a failed job once more; the rules double mem_mb and runtime on each attempt
keep-going: true         # a mesh that fails does not stop the others (see <out>/stats.partial.tsv)
rerun-incomplete: true
printshellcmds: true
scheduler: greedy        # the default ILP scheduler gets slow with tens of thousands of jobs (10 per mesh)

# For every job; the stage rules set their own mem_mb and runtime (minutes) from
# the mesh's file size (workflow/Snakefile), which win over these.
default-resources:
  slurm_partition: "CHANGE-ME"     # your partition (sinfo -s); a placeholder so that a forgotten edit fails at once
  # slurm_account: "CHANGE-ME"     # if your cluster wants an account
  mem_mb: 1000
  runtime: 10

# Overrides for one rule (names in workflow/Snakefile), e.g. a large-mesh corpus:
# set-resources:
#   cone_flatten:
#     mem_mb: 16000
#     runtime: 120

# One SLURM job per mesh rather than one per stage: the stages of a mesh take
# seconds each, so they run one after another inside one job (the stats rule
# runs on the submit host). group-components packs that many meshes into one
# job (with that many cores and the sum of their memory): raise it for a corpus
# of thousands of small meshes, e.g. mesh=20.
groups:
  - mesh_import=mesh
  - discrete_geometry=mesh
  - cone_flatten=mesh
  - cone_round=mesh
  - cross_field=mesh
  - arap_global=mesh
  - export_obj=mesh
  - export_glb=mesh
  - repair_map=mesh
  - report=mesh
group-components:
  - mesh=1
