#!/usr/bin/env bash
# Rewrites docs/errors.md's tables from the catalogue in tests/cli/errors_test.cpp (after adding
# or changing rows): the page's introduction and its closing "Known wrong" section stay as they
# are. ErrorsDoc.ListsEveryRow then checks the page against the catalogue.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/build.sh errors_test >/dev/null
tables=$(mktemp)
trap 'rm -f "$tables"' EXIT
build/tests/errors_test --write-tables "$tables"
python3 - docs/errors.md "$tables" <<'PY'
import sys
page, tables = sys.argv[1], open(sys.argv[2]).read()
text = open(page).read()
start = text.index("\n## bvh\n")
end = text.index("\n## Known wrong")
open(page, "w").write(text[:start] + tables.rstrip("\n") + "\n" + text[end:])
PY
echo "errors-tables: docs/errors.md rewritten from the catalogue"
