/* Renders a projection from C through spherical-traversal's C ABI and writes it as an
 * 8-bit greyscale PGM on a log scale: a clumpy r^-2 wind on 64 log-spaced shells around a
 * hollow core, seen obliquely. Usage: render [OUT.pgm] (default render.pgm). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "spherical_traversal.h"

enum { NR = 64, NT = 32, NP = 64, PX = 400, PY = 300 };

int main(int argc, char **argv) {
  const char *path = argc > 1 ? argv[1] : "render.pgm";
  st_grid_desc desc;
  memset(&desc, 0, sizeof desc);
  desc.convention = ST_CONVENTION_PHYSICS;
  desc.radial = (st_axis){ST_AXIS_LOG, 0.05, 1.0, NR, NULL};
  desc.polar = (st_axis){ST_AXIS_UNIFORM, 0.0, M_PI, NT, NULL};
  desc.azimuthal = (st_axis){ST_AXIS_UNIFORM, 0.0, 2 * M_PI, NP, NULL};
  st_grid *grid = NULL;
  if (st_grid_create(&desc, &grid) != ST_OK) {
    fprintf(stderr, "render: %s\n", st_last_error());
    return 2;
  }
  /* The field at voxel centres, native order [radial][polar][azimuthal]. */
  static double field[NR * NT * NP];
  double ratio = pow(1.0 / 0.05, 1.0 / NR);
  for (int i = 0; i < NR; i++) {
    double r = 0.05 * pow(ratio, i + 0.5);
    for (int j = 0; j < NT; j++) {
      double theta = (j + 0.5) * M_PI / NT;
      for (int k = 0; k < NP; k++) {
        double phi = (k + 0.5) * 2 * M_PI / NP;
        double clumps = 1.0 + 0.8 * sin(5 * phi) * sin(4 * theta) * sin(6 * log(r));
        field[(i * NT + j) * NP + k] = clumps / (r * r);
      }
    }
  }
  st_camera camera;
  memset(&camera, 0, sizeof camera);
  camera.kind = ST_CAMERA_ORTHOGRAPHIC;
  camera.view[0] = 0.4, camera.view[1] = 1.0, camera.view[2] = -0.4;
  camera.up[2] = 1.0;
  camera.extent[0] = 2.2 * PX / PY, camera.extent[1] = 2.2;
  camera.width = PX, camera.height = PY;
  static double image[PX * PY];
  int status = st_project(grid, &camera, "sum", field, NULL, NR * NT * NP, 0.0, "auto", 0,
                          image, PX * PY);
  st_grid_destroy(grid);
  if (status != ST_OK) {
    fprintf(stderr, "render: %s\n", st_last_error());
    return 2;
  }
  double hi = 0.0;
  for (int p = 0; p < PX * PY; p++) hi = image[p] > hi ? image[p] : hi;
  double lo = hi * 1e-3; /* three decades */
  FILE *out = fopen(path, "wb");
  if (out == NULL) {
    perror(path);
    return 1;
  }
  fprintf(out, "P5\n%d %d\n255\n", PX, PY);
  for (int p = 0; p < PX * PY; p++) {
    double t = image[p] > lo ? log10(image[p] / lo) / log10(hi / lo) : 0.0;
    fputc((int)(255.0 * (t > 1.0 ? 1.0 : t) + 0.5), out);
  }
  if (fclose(out) != 0) {
    perror(path);
    return 1;
  }
  printf("render: %dx%d, %s: log scale from %.3e to %.3e\n", PX, PY, path, lo, hi);
  return 0;
}
