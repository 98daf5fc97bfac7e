#!/usr/bin/env bash
# Corpus run (doc/robustness.md): every surface stage over every triangle mesh of CGAL's data
# (Debian libcgal-demo: /usr/share/doc/libcgal-dev/data.tar.gz, data/meshes) and the real vessel
# surfaces of ../shared/data. For each input: check (--allow-open), smooth, improve, cap, remesh
# (`vasc remesh` of the capped surface at its equilateral-equivalent mean edge, the pipeline's
# default size), volume (`vasc volume`, TetGen, of the capped surface), each output checked with
# `vasc check`; prints one
# markdown row per input: what each stage did (ok / the one-line error), and its time.
#   test/robustness/corpus.sh VASC [MESH_LIMIT_KB] > corpus.md   (CORPUS_ONLY=FILE: a subset)
set -uo pipefail
vasc=${1:?usage: corpus.sh VASC [max input kB]}
limit_kb=${2:-100000}
per_stage=${CORPUS_TIMEOUT:-300}
here=$(cd "$(dirname "$0")/../.." && pwd)
shared=${CGAL_VASC_SHARED_DATA:-$here/../shared/data}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
tar xzf /usr/share/doc/libcgal-dev/data.tar.gz -C "$work" data/meshes
inputs=()
while IFS= read -r -d '' f; do inputs+=("$f"); done < <(find "$work/data/meshes" -type f \( -name '*.off' -o -name '*.ply' -o -name '*.stl' -o -name '*.obj' \) -size -${limit_kb}k -print0 | sort -z)
for f in "$shared"/vmtk-aorta-mra/aorta-surface.stl "$shared"/vmtk-aorta-mra/aorta-surface.vtp "$shared"/simvascular-demo/demo.vtp; do
  [ -f "$f" ] && inputs+=("$f")
done

# run STAGE_NAME COMMAND...: sets $cell to "ok T s" or "error: MESSAGE (T s)"
run() {
  local t0 t1 out rc
  t0=$(date +%s.%N)
  out=$(timeout "$per_stage" "$@" 2>&1)
  rc=$?
  t1=$(date +%s.%N)
  local t; t=$(printf '%.2f' "$(echo "$t1 - $t0" | bc)")
  if [ $rc -eq 0 ]; then cell="ok ${t} s"; return 0; fi
  local msg; msg=$(printf '%s\n' "$out" | grep -m1 ': error: ' | sed 's/^vasc [a-z ]*: error: //; s/|/\\|/g; s|'"$work"'/data/meshes/||g; s|'"$shared"'/||g; s|'"$work"'/o/||g' | cut -c1-150)
  [ $rc -eq 124 ] && msg="timeout after ${per_stage} s"
  [ $rc -gt 128 ] && msg="CRASH (signal $((rc - 128))) $msg"
  [ -z "$msg" ] && msg="exit $rc"
  cell="error: $msg (${t} s)"
  return 1
}
# valid OUT [--allow-open]: appends to $cell when the output fails `vasc check` (self-intersections
# not tested: large inputs); "OUTPUT INVALID" when the input passed the same check, else "(as the input)".
valid() {
  local o
  o=$("$vasc" check --no-self-intersections "$@" 2>&1) && return 0
  local why; why=$(printf '%s\n' "$o" | grep -m1 ': error: ' | sed 's/.*surface without self-intersections: //; s/.*error: //; s/|/\\|/g' | cut -c1-100)
  if [ "$input_ok" = 1 ]; then cell="$cell; OUTPUT INVALID: $why"; else cell="$cell; output invalid as the input: $why"; fi
}
have_volume=0
"$vasc" --help 2>/dev/null | grep -q '^  volume ' && have_volume=1

have_remesh=0
"$vasc" --help 2>/dev/null | grep -q '^  remesh ' && have_remesh=1

echo "| input | triangles | check | smooth | improve | cap | remesh | volume (TetGen) |"
echo "|---|---|---|---|---|---|---|---|"
# CORPUS_ONLY=FILE: only the inputs named in FILE (one name a line, as in the table's first column).
only=${CORPUS_ONLY:-}
for f in "${inputs[@]}"; do
  name=${f#"$work"/data/meshes/}; name=${name#"$shared"/}
  if [ -n "$only" ] && ! grep -qxF "$name" "$only"; then continue; fi
  o=$work/o; rm -rf "$o"; mkdir -p "$o"
  ext=${f##*.}
  cp "$f" "$o/in.$ext"
  in=$o/in.$ext
  tris=$("$vasc" check --json --allow-open --no-self-intersections "$in" 2>/dev/null | grep -o '"faces": *[0-9]*' | grep -o '[0-9]*$' | head -1)
  input_ok=0
  "$vasc" check --no-self-intersections --allow-open "$in" > /dev/null 2>&1 && input_ok=1
  run "$vasc" check --allow-open "$in"; c_check=$cell
  sin=$in
  if [ "$ext" = vtp ]; then "$vasc" cap "$in" "$o/in.ply" > /dev/null 2>&1 && sin=$o/in.ply; fi
  if run "$vasc" smooth "$sin" "$o/s.ply"; then valid "$o/s.ply" --allow-open; fi; c_smooth=$cell
  if run "$vasc" improve "$sin" "$o/i.ply"; then valid "$o/i.ply" --allow-open; fi; c_improve=$cell
  if run "$vasc" cap "$in" "$o/c.ply"; then valid "$o/c.ply"; fi; c_cap=$cell
  if [ $have_remesh = 0 ]; then
    c_rem="not run: no \`vasc remesh\` command in this build"
  elif [ -f "$o/c.ply" ]; then
    # size: the edge of an equilateral triangle of the capped surface's mean triangle area, mm
    size=$("$vasc" check --json "$o/c.ply" 2>/dev/null | awk -F'[:,]' '/"area_mm2"/ && !a { a = $2 } /^  "faces"/ { f = $2 } END { if (a > 0 && f > 0) printf "%.6g", sqrt(4 * a / f / sqrt(3)) }')
    if [ -z "$size" ]; then
      c_rem="not run (no size: vasc check --json of the capped surface failed)"
    elif run "$vasc" remesh "$o/c.ply" "$o/r.ply" --size "$size"; then
      valid "$o/r.ply"; c_rem="$cell (size $size mm)"
    else
      c_rem="$cell (size $size mm)"
    fi
  else
    c_rem="not run (no capped surface)"
  fi
  if [ $have_volume = 0 ]; then
    c_vol="not run: no \`vasc volume\` command in this build"
  elif [ -f "$o/c.ply" ]; then
    run "$vasc" volume "$o/c.ply" "$o/mesh.vtu"; c_vol=$cell
  else
    c_vol="not run (no capped surface)"
  fi
  echo "| $name | ${tris:-?} | $c_check | $c_smooth | $c_improve | $c_cap | $c_rem | $c_vol |"
done
