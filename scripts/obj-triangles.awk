# Print an OBJ file's triangles, one a line, "x y z  x y z  x y z" in %g,
# after fan-triangulating each face in file order; absolute and negative
# (relative) vertex indices alike. Compares two meshes by their geometry.
$1 == "v" { nv++; vx[nv] = $2 + 0; vy[nv] = $3 + 0; vz[nv] = $4 + 0 }
$1 == "f" {
  for (k = 2; k <= NF; k++) {
    split($k, part, "/"); i = part[1] + 0
    idx[k - 1] = i < 0 ? nv + 1 + i : i
  }
  for (k = 2; k < NF - 1; k++)
    printf "%g %g %g  %g %g %g  %g %g %g\n",
           vx[idx[1]], vy[idx[1]], vz[idx[1]], vx[idx[k]], vy[idx[k]], vz[idx[k]],
           vx[idx[k + 1]], vy[idx[k + 1]], vz[idx[k + 1]]
}
