#!/usr/bin/env bash
# Every hostile-input case of docs/limits.md through the CLI, one table row each: the exit
# status, peak RSS (GNU time), wall time and the first line of stderr (cut at 160 characters).
#
#     bash benchmarks/hostile_cases.sh [SHADELAB]     # default: the shadelab on PATH
#
# Needs GNU time (/usr/bin/time) and bc. Works in a fresh temporary folder, removed at the end.
set -u
S=$(command -v "${1:-shadelab}") || { echo "no shadelab command: ${1:-shadelab}" >&2; exit 2; }
S=$(realpath "$S")
WORK=$(mktemp -d)
trap 'rm -rf "$WORK"' EXIT
cd "$WORK"
mkfifo fifo.obj; mkfifo fifo.toml
ln -s /dev/zero zero.obj; ln -s /dev/urandom urandom.obj
ln -s loopa.obj loopb.obj; ln -s loopb.obj loopa.obj
truncate -s 256M sparse.obj
python3 - <<'PY'
open('bigfov.toml','w').write('[camera]\neye = [0, 0, 4]\ntarget = [0, 0, 0]\nfov_y = 1'
                              + '0'*400 + '\n')
open('deep.toml','w').write('x = ' + '['*10000 + ']'*10000 + '\n')
import struct
# PLY whose face list claims 2^31-1 entries
hdr=b"ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n"
open('badlist.ply','wb').write(hdr+struct.pack('<9f',0,0,0,1,0,0,0,1,0)+bytes([255])+struct.pack('<3i',0,1,2))
hdr2=b"ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list int int vertex_indices\nend_header\n"
open('badlist2.ply','wb').write(hdr2+struct.pack('<9f',0,0,0,1,0,0,0,1,0)+struct.pack('<i',2**31-1)+struct.pack('<3i',0,1,2))
open('broken.glb','wb').write(b'glTF'+struct.pack('<II',2,100)+b'\0'*8)
open('f0.obj','w').write('v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n')
PY
LONG=$(python3 -c "print('a'*300)")
run() { # label, command...
  local label="$1"; shift
  local t0=$(date +%s.%N)
  timeout 60 /usr/bin/time -f "%M" -o rss.txt "$@" >out.txt 2>err.txt; local rc=$?
  local t1=$(date +%s.%N)
  printf '| %s | `%s` | %s | %s MiB | %.1f s | %s |\n' "$label" "$(echo "$*" | sed "s|$S|shadelab|; s|$LONG|<300×a>|g")" "$rc" "$(( $(tail -1 rss.txt) / 1024 ))" "$(echo "$t1 - $t0" | bc)" "$(grep -v '^$' err.txt | head -1 | sed "s|$LONG|<300×a>|g; s|$WORK/||g" | cut -c1-160)"
}
echo "| case | command | exit | peak RSS | wall | stderr (first line) |"
echo "|---|---|---|---|---|---|"
run "FIFO mesh" $S info fifo.obj
run "FIFO scene" $S render fifo.toml -o o.png
run "link to /dev/zero" $S info zero.obj
run "/dev/zero" $S info /dev/zero
run "link to /dev/urandom" $S info urandom.obj
run "symlink loop" $S info loopa.obj
run "sparse 256 MB OBJ" $S info sparse.obj
run "fov of 401 digits" $S render bigfov.toml -o o.png
run "arrays 10,000 deep" $S render deep.toml -o o.png
run "~nosuchuser path" $S info '~nosuchuser/x.obj'
run "300-byte -o name" $S render -o $LONG.png
run "300-byte mesh name" $S info $LONG.obj
run "300-byte bench --out" $S bench --quick --out $LONG
run "--samples 8" $S render -o o.png --samples 8
run "--samples 4 at 5800²  .npz" $S render -o o.npz --size 5800x5800 --samples 4
run "compare at 8192²" $S compare --size 8192x8192
run "PLY list of 255 (uchar)" $S info badlist.ply
run "PLY list of 2³¹−1" $S info badlist2.ply
run "broken GLB" $S info broken.glb
run "OBJ f 0" $S info f0.obj
DISPLAY=:59 run "DISPLAY=:59 view" $S view
run "directory" $S info .
