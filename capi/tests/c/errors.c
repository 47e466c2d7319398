/* The C ABI's calls and their errors, from C: every call's null pointers, bad values and
 * short buffers give the documented status and a message, never a crash. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "spherical_traversal.h"

static int failures = 0;

#define CHECK(cond)                                                     \
  do {                                                                  \
    if (!(cond)) {                                                      \
      fprintf(stderr, "%s:%d: check failed: %s\n", __FILE__, __LINE__, #cond); \
      failures++;                                                       \
    }                                                                   \
  } while (0)

/* The status is `want` and the last error contains `text`. */
static void expect(int got, int want, const char *text, int line) {
  if (got != want || strstr(st_last_error(), text) == NULL) {
    fprintf(stderr, "line %d: status %d (want %d), message '%s' (want '%s')\n", line, got,
            want, st_last_error(), text);
    failures++;
  }
}
#define EXPECT(call, want, text) expect((call), (want), (text), __LINE__)

static st_axis uniform(double lo, double hi, size_t n) {
  st_axis axis = {ST_AXIS_UNIFORM, lo, hi, n, NULL};
  return axis;
}

/* The seed document's grid: radius 10, 4 x 4 x 4, seed convention. */
static st_grid_desc seed_desc(void) {
  st_grid_desc desc;
  memset(&desc, 0, sizeof desc);
  desc.convention = ST_CONVENTION_SEED;
  desc.radial = uniform(0.0, 10.0, 4);
  desc.polar = uniform(0.0, 2 * M_PI, 4);
  desc.azimuthal = uniform(0.0, 2 * M_PI, 4);
  desc.boundary_tie = ST_TIE_BELOW;
  return desc;
}

static st_ray ray(double ox, double oy, double oz, double dx, double dy, double dz) {
  st_ray r = {{ox, oy, oz}, {dx, dy, dz}, 0.0, INFINITY};
  return r;
}

int main(void) {
  CHECK(strlen(st_version()) > 0);
  st_grid *grid = NULL;
  st_grid *const untouched = (st_grid *)&failures; /* a sentinel no call may overwrite */
  st_grid_desc desc = seed_desc();

  /* Grids. */
  EXPECT(st_grid_create(NULL, &grid), ST_ERROR_NULL, "desc is null");
  EXPECT(st_grid_create(&desc, NULL), ST_ERROR_NULL, "grid is null");
  st_grid_desc bad = desc;
  bad.radial.n = 0;
  grid = untouched;
  EXPECT(st_grid_create(&bad, &grid), ST_ERROR_INVALID, "bad grid");
  CHECK(grid == untouched);
  bad = desc;
  bad.polar.kind = 9;
  EXPECT(st_grid_create(&bad, &grid), ST_ERROR_INVALID, "polar: unknown axis kind 9");
  bad = desc;
  bad.radial.kind = ST_AXIS_EXPLICIT;
  bad.radial.n = SIZE_MAX;
  EXPECT(st_grid_create(&bad, &grid), ST_ERROR_INVALID, "radial: too many edges");
  bad = desc;
  bad.radial.kind = ST_AXIS_LOG;
  EXPECT(st_grid_create(&bad, &grid), ST_ERROR_INVALID, "bad grid");
  CHECK(grid == untouched);
  bad = desc;
  bad.convention = 7;
  EXPECT(st_grid_create(&bad, &grid), ST_ERROR_INVALID, "unknown convention 7");
  bad = desc;
  bad.boundary_tie = 2;
  EXPECT(st_grid_create(&bad, &grid), ST_ERROR_INVALID, "unknown boundary tie 2");
  bad = desc;
  bad.radial.kind = ST_AXIS_WHOLE;
  EXPECT(st_grid_create(&bad, &grid), ST_ERROR_INVALID, "the radial axis needs edges");
  bad = desc;
  bad.polar.kind = ST_AXIS_EXPLICIT;
  bad.polar.n = 2;
  EXPECT(st_grid_create(&bad, &grid), ST_ERROR_NULL, "polar is null");
  double edges[] = {0.0, 2.0, 1.0};
  bad = desc;
  bad.radial.kind = ST_AXIS_EXPLICIT;
  bad.radial.n = 2;
  bad.radial.edges = edges;
  EXPECT(st_grid_create(&bad, &grid), ST_ERROR_INVALID, "strictly increasing");
  bad = desc;
  bad.center[1] = NAN;
  EXPECT(st_grid_create(&bad, &grid), ST_ERROR_INVALID, "centre must be finite");
  CHECK(st_grid_create(&desc, &grid) == ST_OK && grid != NULL);
  size_t shape[3] = {0, 0, 0};
  CHECK(st_grid_shape(grid, shape) == ST_OK && shape[0] == 4 && shape[1] == 4 && shape[2] == 4);
  EXPECT(st_grid_shape(NULL, shape), ST_ERROR_NULL, "grid is null");
  EXPECT(st_grid_shape(grid, NULL), ST_ERROR_NULL, "shape is null");

  /* One ray: the seed document's first example (8 visits, radial 3 innermost-first
   * numbering: native indexing, radial 0 innermost). */
  st_ray first = ray(-13.0, -13.0, -13.0, 1.0, 1.0, 1.0);
  first.t_end = 30.0;
  st_visit visits[16];
  size_t count = 99;
  CHECK(st_walk(grid, &first, visits, 16, &count) == ST_OK && count == 8);
  CHECK(visits[0].index[0] == 3 && visits[0].index[1] == 2 && visits[0].index[2] == 2);
  CHECK(visits[4].index[0] == 0 && visits[4].index[1] == 0 && visits[4].t_enter == 13.0);
  CHECK(visits[3].t_exit == visits[4].t_enter);
  count = 0;
  memset(visits, 0xff, sizeof visits);
  EXPECT(st_walk(grid, &first, visits, 3, &count), ST_ERROR_BUFFER, "8 visits do not fit in 3");
  CHECK(count == 8 && visits[2].index[0] == 1 && visits[3].index[0] == 0xffffffffu);
  count = 0;
  EXPECT(st_walk(grid, &first, NULL, 0, &count), ST_ERROR_BUFFER, "do not fit in 0");
  CHECK(count == 8);
  st_ray miss = ray(0.0, 0.0, 50.0, 1.0, 0.0, 0.0);
  count = 5;
  CHECK(st_walk(grid, &miss, NULL, 0, &count) == ST_OK && count == 0);
  /* The message survives a later successful call. */
  CHECK(strstr(st_last_error(), "do not fit in 0") != NULL);
  EXPECT(st_walk(grid, &first, NULL, 4, &count), ST_ERROR_NULL, "visits is null");
  EXPECT(st_walk(NULL, &first, visits, 16, &count), ST_ERROR_NULL, "grid is null");
  EXPECT(st_walk(grid, NULL, visits, 16, &count), ST_ERROR_NULL, "ray is null");
  EXPECT(st_walk(grid, &first, visits, 16, NULL), ST_ERROR_NULL, "count is null");
  st_ray zero = ray(1.0, 2.0, 3.0, 0.0, 0.0, 0.0);
  count = 5;
  EXPECT(st_walk(grid, &zero, visits, 16, &count), ST_ERROR_INVALID, "direction must not be zero");
  CHECK(count == 0);
  EXPECT(st_walk(grid, &miss, NULL, 4, &count), ST_ERROR_NULL, "visits is null");
  st_ray backwards = first;
  backwards.t_begin = 5.0;
  backwards.t_end = 1.0;
  EXPECT(st_walk(grid, &backwards, visits, 16, &count), ST_ERROR_INVALID, "before t_begin");

  /* Batches: CSR, with an invalid ray listed and the others walked. */
  st_ray rays[3] = {first, zero, ray(0.0, 0.0, 50.0, 1.0, 0.0, 0.0)};
  st_csr *csr = NULL;
  EXPECT(st_walk_batch(grid, rays, 3, "f16x32", 0, &csr), ST_ERROR_INVALID, "unknown kernel 'f16x32'");
  EXPECT(st_walk_batch(grid, NULL, 3, NULL, 0, &csr), ST_ERROR_NULL, "rays is null");
  EXPECT(st_walk_batch(grid, rays, 3, NULL, 0, NULL), ST_ERROR_NULL, "out is null");
  EXPECT(st_walk_batch(NULL, rays, 3, NULL, 0, &csr), ST_ERROR_NULL, "grid is null");
  EXPECT(st_walk_batch(grid, rays, 3, NULL, 100000, &csr), ST_ERROR_INVALID, "threads must be at most");
  CHECK(st_walk_batch(grid, NULL, 0, NULL, 0, &csr) == ST_OK && st_csr_rays(csr) == 0);
  st_csr_free(csr);
  CHECK(st_walk_batch(grid, rays, 3, "scalar", 2, &csr) == ST_OK && csr != NULL);
  CHECK(st_csr_rays(csr) == 3);
  const size_t *offsets = st_csr_offsets(csr);
  CHECK(offsets[0] == 0 && offsets[1] == 8 && offsets[2] == 8 && offsets[3] == 8);
  CHECK(st_csr_visits(csr)[4].t_enter == 13.0);
  CHECK(st_csr_error_count(csr) == 1);
  size_t which = 9;
  const char *why = NULL;
  CHECK(st_csr_error(csr, 0, &which, &why) == ST_OK && which == 1 && strstr(why, "zero") != NULL);
  EXPECT(st_csr_error(csr, 1, &which, &why), ST_ERROR_INVALID, "error 1 of 1");
  EXPECT(st_csr_error(csr, 0, NULL, &why), ST_ERROR_NULL, "is null");
  EXPECT(st_csr_error(csr, 0, &which, NULL), ST_ERROR_NULL, "is null");
  EXPECT(st_csr_error(NULL, 0, &which, &why), ST_ERROR_NULL, "csr is null");
  st_csr_free(csr);
  st_csr_free(NULL);
  CHECK(st_csr_rays(NULL) == 0 && st_csr_offsets(NULL) == NULL && st_csr_visits(NULL) == NULL);
  CHECK(st_csr_error_count(NULL) == 0);
  EXPECT(st_walk_batch_each(grid, rays, 3, NULL, 0, NULL, NULL), ST_ERROR_NULL, "callback is null");
  EXPECT(st_walk_batch_each(NULL, rays, 3, NULL, 0, NULL, NULL), ST_ERROR_NULL, "grid is null");
  EXPECT(st_walk_batch_each(grid, rays, 3, "gpu", 0, NULL, NULL), ST_ERROR_INVALID, "unknown kernel 'gpu'");
  EXPECT(st_walk_batch_each(grid, NULL, 3, NULL, 0, NULL, NULL), ST_ERROR_NULL, "rays is null");

  /* Packets: a bad lane fails alone; null masks are errors. */
  st_ray4 packet;
  memset(&packet, 0, sizeof packet);
  int32_t valid[4] = {ST_LANE_VALID, ST_LANE_VALID, 0, ST_LANE_VALID};
  for (int i = 0; i < 4; i++) {
    packet.org_x[i] = -13.0, packet.org_y[i] = -13.0, packet.org_z[i] = -13.0;
    packet.dir_x[i] = 1.0, packet.dir_y[i] = 1.0, packet.dir_z[i] = 1.0;
    packet.t_end[i] = 30.0;
  }
  packet.dir_x[1] = packet.dir_y[1] = packet.dir_z[1] = 0.0; /* lane 1: zero direction */
  st_visit lanes[4 * 16];
  size_t counts[4] = {77, 77, 77, 77};
  int32_t status[4] = {77, 77, 77, 77};
  EXPECT(st_walk4(valid, grid, &packet, lanes, 16, counts, status), ST_ERROR_INVALID, "lane 1");
  CHECK(status[0] == ST_OK && status[1] == ST_ERROR_INVALID && status[2] == ST_OK && status[3] == ST_OK);
  CHECK(counts[0] == 8 && counts[1] == 0 && counts[2] == 0 && counts[3] == 8);
  CHECK(lanes[3 * 16 + 4].t_enter == 13.0);
  EXPECT(st_walk4(NULL, grid, &packet, lanes, 16, counts, status), ST_ERROR_NULL, "valid is null");
  EXPECT(st_walk4(valid, grid, &packet, lanes, 16, NULL, status), ST_ERROR_NULL, "is null");
  EXPECT(st_walk4(valid, grid, &packet, lanes, 16, counts, NULL), ST_ERROR_NULL, "is null");
  EXPECT(st_walk4(valid, NULL, &packet, lanes, 16, counts, status), ST_ERROR_NULL, "grid is null");
  EXPECT(st_walk4(valid, grid, NULL, lanes, 16, counts, status), ST_ERROR_NULL, "rays is null");
  EXPECT(st_walk4(valid, grid, &packet, NULL, 16, counts, status), ST_ERROR_NULL, "visits is null");
  EXPECT(st_walk4(valid, grid, &packet, lanes, SIZE_MAX / 8, counts, status), ST_ERROR_INVALID,
         "more than memory holds");
  valid[1] = 0;
  memset(lanes, 0xff, sizeof lanes);
  EXPECT(st_walk4(valid, grid, &packet, lanes, 4, counts, status), ST_ERROR_BUFFER, "do not fit in 4");
  CHECK(status[0] == ST_ERROR_BUFFER && counts[0] == 8 && status[1] == ST_OK && counts[1] == 0);
  CHECK(status[3] == ST_ERROR_BUFFER && counts[3] == 8 && lanes[3 * 4].index[0] == 3);
  CHECK(lanes[1 * 4].index[0] == 0xffffffffu); /* the invalid lane's room untouched */
  /* Counts only: capacity 0, no buffer. */
  CHECK(st_walk4(valid, grid, &packet, NULL, 0, counts, status) == ST_ERROR_BUFFER && counts[3] == 8);
  st_ray8 packet8;
  memset(&packet8, 0, sizeof packet8);
  int32_t valid8[8] = {0};
  size_t counts8[8];
  int32_t status8[8];
  CHECK(st_walk8(valid8, grid, &packet8, NULL, 0, counts8, status8) == ST_OK && counts8[7] == 0);
  EXPECT(st_walk8(valid8, NULL, &packet8, NULL, 0, counts8, status8), ST_ERROR_NULL, "grid is null");
  st_ray16 packet16;
  memset(&packet16, 0, sizeof packet16);
  int32_t valid16[16] = {ST_LANE_VALID};
  size_t counts16[16];
  int32_t status16[16];
  EXPECT(st_walk16(valid16, grid, &packet16, NULL, 0, counts16, status16), ST_ERROR_INVALID,
         "lane 0");
  CHECK(status16[0] == ST_ERROR_INVALID && status16[15] == ST_OK);

  /* Projections: a uniform field's column through the centre is the diameter. */
  double field[64];
  for (int i = 0; i < 64; i++) field[i] = 1.0;
  st_camera camera;
  memset(&camera, 0, sizeof camera);
  camera.kind = ST_CAMERA_ORTHOGRAPHIC;
  camera.view[2] = 1.0;
  camera.width = 9;
  camera.height = 9;
  double image[81];
  CHECK(st_project(grid, &camera, "sum", field, NULL, 64, 0.0, "scalar", 1, image, 81) == ST_OK);
  CHECK(fabs(image[40] - 20.0) < 1e-12 && image[0] == 0.0);
  EXPECT(st_project(grid, &camera, "median", field, NULL, 64, 0.0, NULL, 0, image, 81),
         ST_ERROR_INVALID, "unknown integrator 'median'");
  EXPECT(st_project(grid, &camera, "sum", field, NULL, 63, 0.0, NULL, 0, image, 81),
         ST_ERROR_INVALID, "field");
  EXPECT(st_project(grid, &camera, "sum", field, NULL, 64, 0.0, NULL, 0, image, 80),
         ST_ERROR_INVALID, "image of 80 doubles for 9 x 9 pixels");
  EXPECT(st_project(grid, &camera, "emission-absorption", field, NULL, 64, 0.0, NULL, 0, image, 81),
         ST_ERROR_INVALID, "absorption");
  camera.view[2] = 0.0;
  EXPECT(st_project(grid, &camera, "sum", field, NULL, 64, 0.0, NULL, 0, image, 81),
         ST_ERROR_INVALID, "view direction must be non-zero");
  camera.kind = ST_CAMERA_PINHOLE;
  camera.eye[2] = -30.0;
  camera.fov_y = 4.0;
  EXPECT(st_project(grid, &camera, "sum", field, NULL, 64, 0.0, NULL, 0, image, 81),
         ST_ERROR_INVALID, "field of view");
  camera.kind = 9;
  EXPECT(st_project(grid, &camera, "sum", field, NULL, 64, 0.0, NULL, 0, image, 81),
         ST_ERROR_INVALID, "unknown camera kind 9");
  EXPECT(st_project(NULL, &camera, "sum", field, NULL, 64, 0.0, NULL, 0, image, 81),
         ST_ERROR_NULL, "grid is null");
  camera.kind = ST_CAMERA_ORTHOGRAPHIC;
  camera.view[2] = 1.0;
  CHECK(st_project(grid, &camera, NULL, field, NULL, 64, 0.0, NULL, 0, image, 81) == ST_OK);
  CHECK(fabs(image[40] - 20.0) < 1e-12);
  EXPECT(st_project(grid, NULL, "sum", field, NULL, 64, 0.0, NULL, 0, image, 81),
         ST_ERROR_NULL, "camera is null");
  EXPECT(st_project(grid, &camera, "sum", field, NULL, 64, 0.0, NULL, 0, NULL, 81),
         ST_ERROR_NULL, "image is null");
  EXPECT(st_project(grid, &camera, "sum", NULL, NULL, 64, 0.0, NULL, 0, image, 81),
         ST_ERROR_NULL, "field is null");
  EXPECT(st_project(grid, &camera, "sum", field, field, 64, 0.0, NULL, 0, image, 81),
         ST_ERROR_INVALID, "absorption");
  EXPECT(st_project(grid, &camera, "sum", field, NULL, 64, 0.5, NULL, 0, image, 81),
         ST_ERROR_INVALID, "stop_below is only for emission-absorption");
  EXPECT(st_project(grid, &camera, "sum", field, NULL, 64, 0.0, "gpu", 0, image, 81),
         ST_ERROR_INVALID, "unknown kernel 'gpu'");
  camera.up[2] = 3.0;
  EXPECT(st_project(grid, &camera, "sum", field, NULL, 64, 0.0, NULL, 0, image, 81),
         ST_ERROR_INVALID, "up direction");
  camera.up[2] = 0.0;
  camera.width = 0;
  EXPECT(st_project(grid, &camera, "sum", field, NULL, 64, 0.0, NULL, 0, image, 0),
         ST_ERROR_INVALID, "no pixels");

  st_grid_destroy(grid);
  st_grid_destroy(NULL);
  if (failures) {
    fprintf(stderr, "%d checks failed\n", failures);
    return 1;
  }
  printf("capi errors: all checks passed\n");
  return 0;
}
