#!/usr/bin/env bash
# The full-size reproduction (the paper's sizes), as committed under docs/results/.
#
#   scripts/reproduce_full.sh [OUT_DIR] [extra reproduce options, e.g. --executor ray --workers 8]
#
# The first command makes Table I, Figures 3-4 and Figure 7 (about 10 minutes on 2 shared cores);
# the second the time, iterations-vs-horizon, discretisation and online studies (longer). Each
# REPORT.md section names the command that produced it.
set -euo pipefail
cd "$(dirname "$0")/.."
out="${1:-docs/results}"
shift || true
cli="${ROADMAP_STEALTH:-roadmap-stealth}"
"$cli" reproduce qualitative table1 mcts-success -o "$out" "$@"
"$cli" reproduce time mcts-horizon discretisations online -o "$out" "$@"
