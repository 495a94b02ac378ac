#!/usr/bin/env bash
# End-to-end checks of the granular-shear command line: bad input fails with
# one line and writes nothing; an interrupted run resumes to exactly the
# result of an uninterrupted one.
set -u
bin="$1"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
fail() { echo "FAIL: $*"; exit 1; }

cat > "$work/run.toml" <<'TOML'
[grains]
count = 120
radius_min = 1.0
radius_max = 1.3
seed = 4
[contact]
friction = 0.3
[drive]
inertia = 2e-2
strain = 2.5
transient = 0.5
[numerics]
preparation_time = 20
[output]
layers = 8
sample_strain = 0.02
checkpoint_seconds = 0.2
TOML

# --- bad input: exit 2, one line on stderr, nothing written ---
expect_error() {  # expect_error <pattern> <args...>
  local pattern="$1"; shift
  "$bin" "$@" > "$work/stdout" 2> "$work/stderr"; local rc=$?
  [ $rc -eq 2 ] || fail "exit $rc (want 2) for: $*"
  [ "$(wc -l < "$work/stderr")" -eq 1 ] || fail "not one line for: $* -> $(cat "$work/stderr")"
  grep -q -- "$pattern" "$work/stderr" || fail "message lacks '$pattern': $(cat "$work/stderr")"
  [ ! -e "$work/out" ] && [ ! -e "$work/out.partial" ] || fail "output written for: $*"
}
expect_error "cannot open" --config "$work/missing.toml" --out "$work/out"
expect_error "unknown key 'drive.speed'" --config "$work/run.toml" --out "$work/out" --set drive.speed=1
expect_error "radius_min must be > 0" --config "$work/run.toml" --out "$work/out" --set grains.radius_min=-1
expect_error "friction must be in" --config "$work/run.toml" --out "$work/out" --set contact.friction=12
expect_error "malformed TOML" --config <(printf '[grains\ncount=3\n') --out "$work/out"
expect_error "--out is required" --config "$work/run.toml"
expect_error "snapshot_strain must be >= 0" --config "$work/run.toml" --out "$work/out" --set output.snapshot_strain=-1
expect_error "contacts must be true or false" --config "$work/run.toml" --out "$work/out" --set output.contacts=1
expect_error "box too small" --config "$work/run.toml" --out "$work/out" --set grains.count=20 --set output.layers=1
# values that used to run (or write NaN) are refused with the reason
expect_error "drive.pressure must be in" --config "$work/run.toml" --out "$work/out" --set drive.pressure=1e300
expect_error "would take about" --config "$work/run.toml" --out "$work/out" --set numerics.dt=1e-300
expect_error "drive.inertia must be in (0, 1]" --config "$work/run.toml" --out "$work/out" --set drive.inertia=2
# the work estimate is shown before a run
"$bin" --config "$work/run.toml" --print-config | grep -q "^# estimated steps: [0-9]" || fail "--print-config has no estimate"
"$bin" --version | grep -q "granular-shear" || fail "--version"
"$bin" --help | grep -q -- "--resume" || fail "--help"

# --- reference run, uninterrupted ---
"$bin" --config "$work/run.toml" --out "$work/ref" --quiet || fail "reference run failed"
for f in summary.json timeseries.csv profile.csv config.toml manifest.json snapshot.csv \
         trajectory.xyz grains.pvd frames/grains_000000.vtp; do
  [ -s "$work/ref/$f" ] || fail "missing $f"
done
# by default the trajectory holds the final frame only, and no contacts
[ "$(grep -c 'Lattice=' "$work/ref/trajectory.xyz")" -eq 1 ] || fail "default trajectory is not one frame"
[ ! -e "$work/ref/contacts.csv" ] || fail "contacts written without output.contacts"
[ ! -e "$work/ref/checkpoint.bin" ] || fail "checkpoint left in a finished run"
# the manifest lists every file of the folder (but itself) with its size
/usr/bin/python3 - "$work/ref" <<'PY' || fail "manifest.json does not match the files"
import json, os, sys
folder = sys.argv[1]
files = json.load(open(os.path.join(folder, "manifest.json")))["files"]
present = {os.path.relpath(os.path.join(d, f), folder)
           for d, _, names in os.walk(folder) for f in names} - {"manifest.json"}
assert set(files) == present, (sorted(files), sorted(present))
assert {"config.toml", "timeseries.csv", "profile.csv", "snapshot.csv", "summary.json"} <= present
for name, size in files.items():
    assert os.path.getsize(os.path.join(folder, name)) == size, name
PY
# refuses to overwrite a finished run
"$bin" --config "$work/run.toml" --out "$work/ref" --quiet 2>/dev/null && fail "overwrote a finished run"

# --- interrupted run, then --resume ---
"$bin" --config "$work/run.toml" --out "$work/cut" --quiet &
pid=$!
# Stop it as soon as it has sheared a little (the first checkpoint with
# samples), however fast the machine is.
for _ in $(seq 1 600); do
  [ -f "$work/cut.partial/timeseries.csv" ] && [ "$(wc -l < "$work/cut.partial/timeseries.csv")" -gt 3 ] && break
  sleep 0.05
done
kill -TERM $pid
wait $pid; rc=$?
if [ $rc -eq 3 ]; then
  [ -s "$work/cut.partial/checkpoint.bin" ] || fail "no checkpoint after stop"
  [ ! -e "$work/cut" ] || fail "stopped run looks finished"
  "$bin" --config "$work/run.toml" --out "$work/cut" --quiet --set drive.strain=2.6 2>/dev/null \
    && fail "resume without --resume accepted"
  "$bin" --config "$work/run.toml" --out "$work/cut" --quiet --resume --set drive.strain=2.6 2>/dev/null \
    && fail "resume with a changed config accepted"
  # A checkpoint of a build for another instruction set is refused with one
  # line (the build's set is the last item of --version; the copy's is
  # overwritten by as many X).
  isa=$("$bin" --version | sed -n 's/.*, \([^,)]*\))$/\1/p')
  [ -n "$isa" ] || fail "--version names no instruction set"
  cp -r "$work/cut.partial" "$work/other.partial"
  ISA="$isa" perl -pi -e 's/\Q$ENV{ISA}\E/"X" x length($ENV{ISA})/e' "$work/other.partial/checkpoint.bin"
  msg=$("$bin" --config "$work/run.toml" --out "$work/other" --quiet --resume 2>&1) \
    && fail "resume on another instruction set accepted"
  [ "$(printf '%s\n' "$msg" | wc -l)" -eq 1 ] && printf '%s' "$msg" | grep -q "instruction set\|build for" \
    || fail "resume on another instruction set: unclear error: $msg"
  # A checkpoint of the format before (04: frames without masses and momenta)
  # is refused with one line, not continued with frames of two layouts.
  cp -r "$work/cut.partial" "$work/old.partial"
  perl -pi -e 's/^GSCKPT05/GSCKPT04/' "$work/old.partial/checkpoint.bin"
  head -c 8 "$work/old.partial/checkpoint.bin" | grep -q '^GSCKPT04$' || fail "checkpoint magic not found"
  msg=$("$bin" --config "$work/run.toml" --out "$work/old" --quiet --resume 2>&1) \
    && fail "resume of a format-04 checkpoint accepted"
  [ "$(printf '%s\n' "$msg" | wc -l)" -eq 1 ] && printf '%s' "$msg" | grep -q "not a checkpoint of this simulator version" \
    || fail "resume of a format-04 checkpoint: unclear error: $msg"
  "$bin" --config "$work/run.toml" --out "$work/cut" --quiet --resume || fail "resume failed"
else
  echo "note: run finished (rc=$rc) before the signal; resume not exercised"
  exit 1
fi
# Identical physics: every averaged number the same as without the stop.
strip() { grep -v -E '"(wall_seconds|solver_seconds|search_seconds)"' "$1"; }
diff <(strip "$work/ref/summary.json") <(strip "$work/cut/summary.json") || fail "resumed summary differs"
cmp -s "$work/ref/profile.csv" "$work/cut/profile.csv" || fail "resumed profile differs"
cmp -s "$work/ref/trajectory.xyz" "$work/cut/trajectory.xyz" || fail "resumed trajectory differs"
echo "cli_test: all checks passed"
