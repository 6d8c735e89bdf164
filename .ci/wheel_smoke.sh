#!/usr/bin/env bash
# Wheel smoke (called by .ci/run after `make test`): build the wheel, install it in a scratch venv as a user
# would (torch first, the wheel, imitation --no-deps), then from a folder outside the repository run each
# console script once. Fails on a non-zero exit status, a missing output, or build leftovers in the tree.
#   bash .ci/wheel_smoke.sh            (KEEP_SCRATCH=1 keeps the scratch folder and prints its path)
set -euo pipefail
REPO="$(cd "$(dirname "$0")/.." && pwd)"
SCRATCH="$(mktemp -d "${TMPDIR:-/tmp}/sb3-slgail-wheel.XXXXXX")"
if [ "${KEEP_SCRATCH:-0}" = 1 ]; then echo "[wheel-smoke] scratch folder: $SCRATCH"; else trap 'rm -rf "$SCRATCH"' EXIT; fi
export OMP_NUM_THREADS="${OMP_NUM_THREADS:-1}" MKL_NUM_THREADS="${MKL_NUM_THREADS:-1}"
START=$SECONDS
step() { echo "[wheel-smoke] $(( SECONDS - START ))s: $*"; }
fail() { echo "[wheel-smoke] FAILED: $*" >&2; exit 1; }
run() {  # run NAME CMD...: CMD's output to $SCRATCH/NAME.log; on failure its tail and the status
    local name=$1 status=0; shift
    "$@" >"$SCRATCH/$name.log" 2>&1 || status=$?
    if [ "$status" != 0 ]; then
        tail -n 40 "$SCRATCH/$name.log" >&2
        fail "$name exited with status $status ($*)"
    fi
}

step "building the wheel"
new_files() { git -C "$REPO" status --porcelain --ignored 2>/dev/null | grep '^??\|^!!' || true; }  # leftovers are new files
TREE_BEFORE="$(new_files)"
python3 -m venv "$SCRATCH/venv"
VENV="$SCRATCH/venv/bin"
run pip-upgrade "$VENV/python" -m pip install --quiet --upgrade pip
run wheel "$VENV/python" -m pip wheel --no-deps --wheel-dir "$SCRATCH/dist" "$REPO"
WHEEL="$(ls "$SCRATCH"/dist/sb3_slgail-*.whl)"
grep -q "BuildBackendWarning\|SetuptoolsDeprecationWarning\|SetuptoolsWarning" "$SCRATCH/wheel.log" \
    && { grep -A3 "Warning" "$SCRATCH/wheel.log" >&2; fail "setuptools warned building the wheel"; }
[ "$(new_files)" = "$TREE_BEFORE" ] || fail "building the wheel left files in the tree: $(diff <(echo "$TREE_BEFORE") <(new_files))"
"$VENV/python" -m zipfile -l "$WHEEL" >"$SCRATCH/wheel-files.txt"
for f in sb3_slgail/zoo_configs/sac.yml sb3_slgail/zoo_configs/general/sac.yml phantom_omni/__init__.py \
         slgail_paper/reproduce/__init__.py; do
    grep -q "^$f " "$SCRATCH/wheel-files.txt" || fail "$f is not in $(basename "$WHEEL")"
done

step "installing $(basename "$WHEEL") (torch==2.13.0 first, imitation --no-deps last)"
run torch "$VENV/pip" install --quiet --no-compile torch==2.13.0  # no-compile: byte-compiling all of torch is slow
run install "$VENV/pip" install --quiet --no-compile "$WHEEL"
run imitation "$VENV/pip" install --quiet --no-compile --no-deps imitation==1.0.1

WORK="$SCRATCH/work"  # outside the repository: nothing of the source tree on the path
mkdir -p "$WORK"
cd "$WORK"

step "import sb3_slgail, phantom_omni, slgail_paper"
run import "$VENV/python" -c "
import sb3_slgail, phantom_omni, slgail_paper, sb3_slgail.zoo as zoo
for m in (sb3_slgail, phantom_omni, slgail_paper):
    assert '$REPO' not in m.__file__ and 'site-packages' in m.__file__, m.__file__
assert zoo.ZOO_CONFIGS.joinpath('recurrent_sac.yml').is_file() and 'site-packages' in str(zoo.ZOO_CONFIGS)
print('imported from', sb3_slgail.__file__.rsplit('/sb3_slgail/', 1)[0])"
tail -n 1 "$SCRATCH/import.log"

step "sb3-slgail-train --algo recurrent_sac (300 steps)"
run train "$VENV/sb3-slgail-train" --algo recurrent_sac --env PhantomOmniTracking-v0 -n 300 -f logs \
    --eval-freq -1 --seed 0 -params buffer_size:1000 learning_starts:100 batch_size:32
RUN_FOLDER=logs/recurrent_sac/PhantomOmniTracking-v0_1
for f in PhantomOmniTracking-v0.zip PhantomOmniTracking-v0/config.yml PhantomOmniTracking-v0/args.yml \
         PhantomOmniTracking-v0/vecnormalize.pkl; do
    [ -f "$RUN_FOLDER/$f" ] || fail "sb3-slgail-train wrote no $RUN_FOLDER/$f"
done
grep -q "site-packages/sb3_slgail/zoo_configs/recurrent_sac.yml" "$SCRATCH/train.log" \
    || fail "sb3-slgail-train did not read the package's zoo_configs/recurrent_sac.yml"
grep "zoo_configs\|^Saving to\|sb3-slgail-train" "$SCRATCH/train.log" | tail -n 3

step "sb3-slgail-enjoy on that run (--no-render -n 20)"
run enjoy "$VENV/sb3-slgail-enjoy" --algo recurrent_sac --env PhantomOmniTracking-v0 -f logs --exp-id 1 \
    --no-render -n 20
tail -n 2 "$SCRATCH/enjoy.log"

step "sb3-slgail-reproduce without agents in the current folder (must fail with one line)"
if "$VENV/sb3-slgail-reproduce" --output no-agents >"$SCRATCH/no-agents.log" 2>&1; then
    fail "sb3-slgail-reproduce succeeded without agents"
fi
grep -q "^error: no shipped agents under $WORK/trained-agents" "$SCRATCH/no-agents.log" \
    || { cat "$SCRATCH/no-agents.log" >&2; fail "no one-line message saying where the agents are expected"; }
tail -n 1 "$SCRATCH/no-agents.log"

step "sb3-slgail-reproduce --agents $REPO/trained-agents (shipped mode)"
run reproduce "$VENV/sb3-slgail-reproduce" --agents "$REPO/trained-agents" --eval-seeds 0 --output shipped --no-rerun
[ -f shipped/results.json ] && [ -f shipped/report.md ] || fail "sb3-slgail-reproduce wrote no results.json / report.md"
grep -q "'tables'\|Traceback" "$SCRATCH/reproduce.log" && fail "sb3-slgail-reproduce dumped its results or a traceback"
sed -n '/^\[reproduce\] done/,$p' "$SCRATCH/reproduce.log"

[ "$(new_files)" = "$TREE_BEFORE" ] || fail "the smoke left files in the tree: $(diff <(echo "$TREE_BEFORE") <(new_files))"
step "all console scripts passed from $WORK"
