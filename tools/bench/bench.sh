#!/usr/bin/env bash
# Build the release binaries, then run the benchmark (tools/bench/bench.py) and
# write BENCHMARKS.md. Extra arguments go to bench.py (see --help), e.g.
#   tools/bench/bench.sh --only fandisk,bunny_1k --out /tmp/BENCH.md
set -euo pipefail
cd "$(dirname "$0")/../.."
cargo build --release --locked --workspace --bins --quiet
exec python3 tools/bench/bench.py --bin target/release "$@"
