#!/usr/bin/env bash
# The on-board tracker for n = 1..6: code size (text + data) and stack use for a Cortex-M7 with a
# double-precision FPU, and the time per step on this machine. Prints the table of BENCHMARKS.md
# ("The on-board tracker"). Not part of CI: it installs Debian's arm-none-eabi-gcc when missing.
#
#   bash tests/firmware/tracker-size.sh
#
# Size: the tracker, the module's track_step and the plan's jet as a firmware link keeps them
# (-ffunction-sections, --gc-sections from xynr_nN_tracker_init, _set_masses and _step); libm's sin, cos,
# sqrt and atan2 are left unresolved and not counted. Stack: -fstack-usage of the deepest
# chain, xynr_nN_tracker_step (with the try_step it inlines) plus the deepest of its callees
# (xynr_nN_track_step, xynr_plan_jet, eq3_force, or predicted_command with the larger of
# xynr_nN_flat_map and xynr_plan_jet); libm's frames are not counted. Time: host cc -O2, a
# tracker at rest on a constant plan, 200000 steps, restored from a copy before each step so that
# every step takes the full path (the copy's own time is measured and subtracted).
set -euo pipefail
cd "$(dirname "$0")/../.."
if ! command -v arm-none-eabi-gcc >/dev/null; then
    apt-get update >/dev/null && apt-get install -y gcc-arm-none-eabi binutils-arm-none-eabi >/dev/null
fi
C=generated/c
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
ARM=(arm-none-eabi-gcc -std=c99 -Os -mcpu=cortex-m7 -mfpu=fpv5-d16 -mfloat-abi=hard -mthumb
     -ffunction-sections -fdata-sections -fstack-usage -Wall -Wextra -Werror -pedantic)
su() { awk -v f="$2" -F'\t' '{ split($1, a, ":"); if (a[length(a)] == f) print $2 }' "$1" | head -1; }
echo "| n | text + data, Cortex-M7 -Os (bytes) | stack (bytes) | time per step, this machine (µs) |"
echo "|---|---|---|---|"
for n in 1 2 3 4 5 6; do
    d="$tmp/n$n"; mkdir -p "$d"
    (cd "$d" && "${ARM[@]}" -c "$OLDPWD/$C/xynr_n$n.c" "$OLDPWD/$C/xynr_n${n}_tracker.c" "$OLDPWD/$C/xynr_plan.c")
    arm-none-eabi-gcc -mcpu=cortex-m7 -mfpu=fpv5-d16 -mfloat-abi=hard -mthumb -nostdlib -Wl,--gc-sections \
        -Wl,-e,xynr_n${n}_tracker_step -Wl,--undefined=xynr_n${n}_tracker_init \
        -Wl,--undefined=xynr_n${n}_tracker_set_masses \
        -Wl,--unresolved-symbols=ignore-all "$d"/*.o -o "$d/fw.elf"
    read -r text data _ < <(arm-none-eabi-size "$d/fw.elf" | tail -1)
    s_step=$(su "$d/xynr_n${n}_tracker.su" "xynr_n${n}_tracker_step")
    s_try=$(su "$d/xynr_n${n}_tracker.su" "try_step"); s_try=${s_try:-0}
    s_track=$(su "$d/xynr_n$n.su" "xynr_n${n}_track_step")
    s_jet=$(su "$d/xynr_plan.su" "xynr_plan_jet")
    s_flat=$(su "$d/xynr_n$n.su" "xynr_n${n}_flat_map")
    s_pred=$(su "$d/xynr_n${n}_tracker.su" "predicted_command"); s_pred=${s_pred:-0}
    pred=$((s_pred + (s_flat > s_jet ? s_flat : s_jet)))
    s_force=$(su "$d/xynr_n${n}_tracker.su" "eq3_force"); s_force=${s_force:-0}
    deepest=$((s_track > s_jet ? s_track : s_jet)); deepest=$((pred > deepest ? pred : deepest))
    deepest=$((s_force > deepest ? s_force : deepest))
    stack=$((s_step + s_try + deepest))
    sed "s/@N@/$n/g" tests/firmware/tracker_time.c > "$d/time.c"
    cc -std=c99 -O2 -I "$C" "$d/time.c" "$C/xynr_n$n.c" "$C/xynr_n${n}_tracker.c" "$C/xynr_plan.c" -o "$d/time" -lm
    us=$("$d/time")
    echo "| $n | $((text + data)) | $stack | $us |"
done
