#!/usr/bin/env bash
# Remakes the data behind docs/robustness.md's tables that no quick test can recompute: the
# ideal-sensor sweep, the sensor-noise loop, the `antisway scan` tables, the whole-crossing
# sweep and the diagnosis sweeps (sweeps/diagnose/). Each command is the one the doc prints
# (only --out is pointed at a scratch directory); the small files its tables are read from
# (a sweep's aggregate.json and spec.toml, a scan's scan.csv and scan.json) are copied into
# docs/robustness/data/<name>/, and docs/robustness/data/README.md records each command, the
# commit and the date.
#
# Those files are committed data: their provenance is this script and the commit it ran at
# (README.md says which). crates/antisway-sweep/tests/doc_numbers.rs checks the doc's tables
# against them, so after a change that moves a number, rerun this script, rerun that test and
# fix what it names.
#
# Not run here: `antisway optimize` (minutes; sweeps/tuned/ holds its outputs) and the default
# sweep (its aggregate.json is docs/robustness/aggregate.json, checked by the CLI's own test).
# Takes about 3 minutes on the project's 2-core machine (2 min 38 s otherwise idle).
#
# Usage: tools/docs_data.sh   (from anywhere; it works from the repository's root)
set -euo pipefail
# printf's %f reads and writes a decimal point whatever the user's locale.
export LC_ALL=C

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
data="docs/robustness/data"

cargo build --release -p antisway
# On PATH so the commands below read exactly as the doc writes them.
PATH="$root/target/release:$PATH"

# The large outputs (samples.csv, figures, run CSVs) stay here and are thrown away.
scratch="$(mktemp -d)"
trap 'rm -rf "$scratch"' EXIT

commit="$(git rev-parse --short HEAD)"
# Data made from a tree with uncommitted changes is not that commit's; say so. The docs, the
# tools and the tests do not go into the binary or the specs, so edits to them do not count.
if [ -n "$(git status --porcelain --untracked-files=no -- ':(exclude)docs' ':(exclude)tools' \
    ':(exclude)*.md' ':(exclude,glob)crates/*/tests/**')" ]; then
    commit="$commit (with uncommitted changes)"
fi
started="$(date -u '+%Y-%m-%d %H:%M UTC')"

# The runs write into a staging copy that replaces $data only once all have succeeded, so a
# failed run leaves the committed data as it was.
staged="$scratch/data"
mkdir -p "$staged"
index="$scratch/index.md"
: >"$index"

# run NAME FILES COMMAND…: runs COMMAND (its --out is $scratch/NAME), copies FILES (space
# separated, relative to that directory) into $staged/NAME and notes the command and its time.
run() {
    local name="$1" files="$2"
    shift 2
    local t0 t1 seconds f list
    read -ra list <<<"$files"
    t0="$(date +%s.%N)"
    # Progress goes to a log, shown if the command fails.
    if ! "$@" >"$scratch/$name.stdout" 2>"$scratch/$name.stderr"; then
        cat "$scratch/$name.stderr" >&2
        echo "docs_data.sh: $name failed" >&2
        exit 1
    fi
    t1="$(date +%s.%N)"
    seconds="$(awk -v a="$t0" -v b="$t1" 'BEGIN { print b - a }')"
    mkdir -p "$staged/$name"
    for f in "${list[@]}"; do
        cp "$scratch/$name/$f" "$staged/$name/$f"
    done
    printf '%-32s %6.1f s\n' "$name" "$seconds" >&2
    {
        printf -- '- `%s/` (%.1f s):\n\n  ```text\n ' "$name" "$seconds"
        # The command with --out's scratch path written as the name it stands for.
        local arg
        for arg in "$@"; do
            arg="${arg//"$scratch"/OUT}"
            if [[ "$arg" =~ [[:space:]\"\'\{] ]]; then
                printf " '%s'" "$arg"
            else
                printf ' %s' "$arg"
            fi
        done
        printf '\n  ```\n\n'
    } >>"$index"
}

sweep_files="aggregate.json spec.toml"
# scan.json has the figures at full precision (and the scenario that ran), scan.csv at six
# decimals.
scan_files="scan.csv scan.json"

# "The same sweep with an ideal angle sensor".
run ideal-sensor "$sweep_files" antisway sweep sweeps/default.toml \
    --set 'parameters.sensor_noise = { dist = "constant", value = 0.0 }' \
    --set 'parameters.sensor_bias = { dist = "constant", value = 0.0 }' \
    --out "$scratch/ideal-sensor" --quiet

# "How much sensor noise each controller tolerates": the doc's loop.
for n in 0.0 0.0001 0.00025 0.0005 0.001; do
    run "noise-$n" "$sweep_files" antisway sweep sweeps/default.toml \
        --set "parameters.sensor_noise = { dist = \"constant\", value = $n }" \
        --set 'parameters.sensor_bias = { dist = "constant", value = 0.0 }' \
        --out "$scratch/noise-$n" --quiet
done
# The doc says the σ = 0 run is byte-identical to the ideal-sensor one; check it is.
if cmp -s "$scratch/ideal-sensor/samples.csv" "$scratch/noise-0.0/samples.csv"; then
    same_noise_zero="byte-identical"
else
    same_noise_zero="DIFFERENT (the doc says they are byte-identical)"
fi

# `antisway scan`: the latency scan, the integral-gain scan and the latency × wind grid.
run scan-latency "$scan_files" antisway scan paper-tail --param sensor.latency=0:0.03:0.005 \
    --controller pid --controller sweeps/tuned/margin_pid.toml \
    --controller feedforward-fuzzy-pid --controller adrc --out "$scratch/scan-latency"
run scan-pid-ki "$scan_files" antisway scan paper-tail --set 'controller.kind="pid"' \
    --param controller.pid.ki=0.072,0.3,0.6,1.2,2.4 --out "$scratch/scan-pid-ki"
run scan-latency-wind "$scan_files" antisway scan paper-tail --param sensor.latency=0:0.02:0.005 \
    --param wind.force=0:12:3 --controller pid --controller adrc \
    --out "$scratch/scan-latency-wind"

# "The whole crossing (both arms)".
run full-crossing "$sweep_files" antisway sweep sweeps/full_crossing.toml \
    --out "$scratch/full-crossing"

# The diagnosis of the feedforward fuzzy PID: one factor at a time, then the variants.
for factor in friction payload sensor_bias sensor_noise wind; do
    run "diagnose-factor_$factor" "$sweep_files" antisway sweep \
        "sweeps/diagnose/factor_$factor.toml" --out "$scratch/diagnose-factor_$factor"
done
run diagnose-variants "$sweep_files" antisway sweep sweeps/diagnose/variants.toml \
    --out "$scratch/diagnose-variants"

{
    cat <<EOF
# Data behind docs/robustness.md's tables

Made by \`tools/docs_data.sh\` at commit $commit, started $started (the release binary of that
tree). Do not edit these files by hand: rerun the script. \`crates/antisway-sweep/tests/doc_numbers.rs\`
checks docs/robustness.md's tables against them.

Each directory holds the small outputs the doc's tables are read from (a sweep's
\`aggregate.json\` and the \`spec.toml\` that ran, overrides in place; a scan's \`scan.csv\` and \`scan.json\`);
the large ones (\`samples.csv\`, figures) are not kept. \`OUT\` below is a scratch directory,
with the run's time in parentheses:

EOF
    cat "$index"
    echo "The σ = 0 run's samples.csv against the ideal-sensor run's: $same_noise_zero."
} >"$staged/README.md"
rm -rf "$data"
cp -r "$staged" "$data"

echo "wrote $data (commit $commit)" >&2
