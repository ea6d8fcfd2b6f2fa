#!/bin/sh
# Print the Cornell box as OBJ on stdout: the room and the two blocks from
# the measurements the Cornell University Program of Computer Graphics
# publishes ("Cornell Box Data", units mm, front open, light not a face).
# The faces come in the order fpgray-render's materials rely on:
# floor (3 quads), ceiling, back wall, green wall (x = 0), red wall
# (x ~ 556), the short block (top, 4 sides), the tall block (top, 4 sides);
# each quad is fan-triangulated by the loader into 2 triangles, 34 in all.
set -eu
n=0
quad() {  # quad "x y z" "x y z" "x y z" "x y z": four corners in winding order
  for v in "$1" "$2" "$3" "$4"; do echo "v $v"; done
  echo "f $((n + 1)) $((n + 2)) $((n + 3)) $((n + 4))"
  n=$((n + 4))
}
# side x0 z0 x1 z1 h: the block wall from corner 0 to corner 1, height h
side() { quad "$1 0 $2" "$1 $5 $2" "$3 $5 $4" "$3 0 $4"; }

echo "# Cornell box (Cornell University Program of Computer Graphics data)"
echo "# written by fpgray's scripts/cornell-box.sh"
echo "o floor"
quad "552.8 0 0" "0 0 0" "0 0 559.2" "549.6 0 559.2"
quad "290 0 114" "240 0 272" "82 0 225" "130 0 65"
quad "472 0 406" "314 0 456" "265 0 296" "423 0 247"
echo "o ceiling"
quad "556 548.8 0" "556 548.8 559.2" "0 548.8 559.2" "0 548.8 0"
echo "o back_wall"
quad "549.6 0 559.2" "0 0 559.2" "0 548.8 559.2" "556 548.8 559.2"
echo "o green_wall"
quad "0 0 559.2" "0 0 0" "0 548.8 0" "0 548.8 559.2"
echo "o red_wall"
quad "552.8 0 0" "549.6 0 559.2" "556 548.8 559.2" "556 548.8 0"
echo "o short_block"
quad "130 165 65" "82 165 225" "240 165 272" "290 165 114"
side 290 114 240 272 165
side 130 65 290 114 165
side 82 225 130 65 165
side 240 272 82 225 165
echo "o tall_block"
quad "423 330 247" "265 330 296" "314 330 456" "472 330 406"
side 423 247 472 406 330
side 472 406 314 456 330
side 314 456 265 296 330
side 265 296 423 247 330
