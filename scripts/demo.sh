#!/usr/bin/env bash
# Set up (if needed), build the demo dataset on the embedded defaults, and write its QA report.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
OUT="${1:-out/demo}"
status=0
.venv/bin/svlight build configs/demo.toml --out "$OUT" || status=$?
if .venv/bin/svlight report --help >/dev/null 2>&1; then
  .venv/bin/svlight report "$OUT" --out "$OUT/report" || status=$?
  echo "QA report: $OUT/report/index.html"
fi
.venv/bin/svlight status "$OUT"
exit $status
