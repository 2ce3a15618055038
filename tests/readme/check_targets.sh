#!/usr/bin/env bash
# Every target the README names works after the README's install alone.
#
# Builds a fresh virtual environment, runs in it exactly the README's first install command
# (read from README.md, the part before `&& snakemake`), then runs each named target of the
# README ("Named targets: ...") on the tiny config in one temporary directory, and renders the
# report's HTML in headless Chromium (tests/report/check_report.py on that run). The
# benchmark's jobs run at a reduced size (tests/readme/targets.yaml). .ci/run calls this.
#
# Usage: tests/readme/check_targets.sh [WORKDIR]   (default: a new temporary directory)
set -euo pipefail
repo="$(cd "$(dirname "$0")/../.." && pwd)"
work="${1:-$(mktemp -d)}"
mkdir -p "$work"

install=$(python3 - "$repo/README.md" <<'PY'
import re, sys
text = open(sys.argv[1], encoding="utf-8").read()
block = re.search(r"```bash\n(pip install[^\n]*)\n```", text).group(1)
print(block.split("&& snakemake")[0].strip().rstrip("&").strip())
PY
)
targets=$(python3 - "$repo/README.md" <<'PY'
import re, sys
text = " ".join(open(sys.argv[1], encoding="utf-8").read().split())
line = re.search(r"Named targets: `snakemake --cores 2 ([^`]*)`(.*?)Every table caption", text)
names = [t.strip() for t in line.group(1).split("|")]
names += re.findall(r"`([a-z_]+)` \(", line.group(2))
print(" ".join(dict.fromkeys(names)))
PY
)
echo "README install: $install"
echo "README targets: $targets"

if [ ! -x "$work/venv/bin/python" ]; then  # (a WORKDIR given twice reuses its venv)
    python3 -m venv "$work/venv"
    # shellcheck disable=SC1091
    source "$work/venv/bin/activate"
    (cd "$repo" && eval "$install") >"$work/install.log" 2>&1 || { tail -20 "$work/install.log"; exit 1; }
fi
# shellcheck disable=SC1091
source "$work/venv/bin/activate"

run="$work/run"
mkdir -p "$run"
for t in $targets; do
    echo "== snakemake $t"
    python -m snakemake "$t" --snakefile "$repo/Snakefile" --directory "$run" --cores 2 \
        --configfile "$repo/config/config.yaml" "$repo/config/tiny.yaml" "$repo/tests/readme/targets.yaml" \
        >"$work/$t.log" 2>&1 || { echo "target $t failed:"; tail -30 "$work/$t.log"; exit 1; }
done
test -s "$run/results/report.html"
# The report of that run rendered in Chromium.
python "$repo/tests/report/check_report.py" --report "$run/results/report.html" --results "$run/results" --out "$work/report-check"
echo "check_targets: every README target ran after the README's install alone"
