# incflat Snakemake workflow: the corpus and where things go (workflow/README.md).
# Every relative path here is relative to the repository root (the Snakefile
# runs its jobs there, wherever snakemake is started).

# Artifacts: <out>/<name>/mesh.art ... param.glb, report/ (what `make run OUT=<out>` writes),
# plus <out>/stats.tsv, <out>/logs/<name>/<stage>.log, <out>/benchmarks/<name>/<stage>.tsv.
out: out

# The stage binaries (`make build` or `cargo build --release --locked --workspace --bins`).
bin: target/release

# The corpus: name -> mesh path (OBJ, OFF, PLY, glTF/GLB). A name is the mesh's
# folder under <out>; `make run MESH=<path>` uses the file's stem. An entry can
# also be a mapping with options, like the Makefile's variables:
#   mymesh: {path: m.off, cones: m.sings, weld: true, arap_config: config/arap-global-unguarded.toml}
# cones= (make's CONES=) and a non-default arap_config (make's ARAP_CONFIG=)
# give the run make's folder name: <name>-<cones file name>-<arap config stem>.
# meshes_glob or meshes_file (below), when given, replace this list.
meshes:
  torus: fixtures/meshes/torus.obj
  cube: fixtures/meshes/cube.obj
  annulus: fixtures/meshes/annulus.obj

# A corpus by glob (one pattern or a list; ** recurses), e.g.
#   --config meshes_glob='../shared/meshes/small/*.obj'
# Names are the files' stems; two meshes with the same stem are an error.
meshes_glob: ""

# A corpus as a text file: one mesh path per line; blank lines and lines
# starting with # are skipped; `name<TAB>path` names a mesh explicitly.
meshes_file: ""

# Defaults for meshes from meshes_glob / meshes_file (and entries without the option).
weld: false                              # make's WELD=1: mesh-io import --weld
arap_config: config/arap-global.toml     # make's ARAP_CONFIG

# incflat-report's pictures and HTML page (make run writes them too); false
# skips them (the slowest stage on small meshes).
report: true
