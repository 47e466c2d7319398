// From C++: the packet calls against single-ray calls (every lane's visits bit for bit,
// masks respected), the per-ray callback against single-ray calls, and the seed's C++ API
// drop-in on the seed document's worked examples.
#include <cstdlib>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <mutex>
#include <random>
#include <vector>

#include "spherical_traversal.h"
#include "spherical_volume_rendering_util.h"

static int failures = 0;
#define CHECK(cond)                                                                     \
  do {                                                                                  \
    if (!(cond)) {                                                                      \
      std::fprintf(stderr, "%s:%d: check failed: %s\n", __FILE__, __LINE__, #cond);     \
      failures++;                                                                       \
    }                                                                                   \
  } while (0)

static std::vector<st_visit> walk_one(const st_grid *grid, const st_ray &ray) {
  std::vector<st_visit> out(256);
  std::size_t count = 0;
  if (st_walk(grid, &ray, out.data(), out.size(), &count) != ST_OK) count = 0;
  out.resize(count);
  return out;
}

static bool same(const st_visit *a, const std::vector<st_visit> &b, std::size_t n) {
  if (n != b.size()) return false;
  for (std::size_t i = 0; i < n; i++) {
    if (std::memcmp(a[i].index, b[i].index, sizeof a[i].index) != 0 ||
        a[i].t_enter != b[i].t_enter || a[i].t_exit != b[i].t_exit)
      return false;
  }
  return true;
}

template <std::size_t N, typename Packet, typename Walk>
static void check_packets(const st_grid *grid, Walk walk, std::mt19937_64 &rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int round = 0; round < 50; round++) {
    Packet packet;
    std::memset(&packet, 0, sizeof packet);
    int32_t valid[N];
    std::vector<st_ray> rays(N);
    for (std::size_t i = 0; i < N; i++) {
      st_ray r = {{15 * u(rng), 15 * u(rng), 15 * u(rng)}, {u(rng), u(rng), u(rng)}, 0.0, INFINITY};
      rays[i] = r;
      packet.org_x[i] = r.origin[0], packet.org_y[i] = r.origin[1], packet.org_z[i] = r.origin[2];
      packet.dir_x[i] = r.direction[0], packet.dir_y[i] = r.direction[1], packet.dir_z[i] = r.direction[2];
      packet.t_begin[i] = r.t_begin, packet.t_end[i] = r.t_end;
      valid[i] = (rng() % 5 == 0) ? 0 : ST_LANE_VALID;
    }
    // Now and then a lane with a zero direction, which fails alone.
    const std::size_t bad = round % 3 == 0 ? rng() % N : N;
    if (bad < N) {
      packet.dir_x[bad] = packet.dir_y[bad] = packet.dir_z[bad] = 0.0;
      rays[bad].direction[0] = rays[bad].direction[1] = rays[bad].direction[2] = 0.0;
    }
    // Every other round, room for 3 visits a lane: the longer lanes report their counts.
    const std::size_t capacity = round % 2 ? 3 : 256;
    std::vector<st_visit> visits(N * capacity);
    std::size_t counts[N];
    int32_t status[N];
    walk(valid, grid, &packet, visits.data(), capacity, counts, status);
    for (std::size_t i = 0; i < N; i++) {
      if (valid[i] != ST_LANE_VALID) {
        CHECK(counts[i] == 0 && status[i] == ST_OK);
        continue;
      }
      const auto want = walk_one(grid, rays[i]);
      if (i == bad) {
        CHECK(status[i] == ST_ERROR_INVALID && counts[i] == 0);
      } else if (want.size() > capacity) {
        CHECK(status[i] == ST_ERROR_BUFFER && counts[i] == want.size());
        const std::vector<st_visit> head(want.begin(), want.begin() + capacity);
        CHECK(same(&visits[i * capacity], head, capacity));
      } else {
        CHECK(status[i] == ST_OK && same(&visits[i * capacity], want, counts[i]));
      }
    }
  }
}

struct Collected {
  std::mutex lock;
  std::vector<std::vector<st_visit>> visits;
  std::vector<int> calls;
  std::vector<bool> failed;
};

// The callback must not throw: it returns into the library's threads.
static void collect(void *user, std::size_t ray, const st_visit *visits, std::size_t count,
                    const char *error) noexcept {
  auto *c = static_cast<Collected *>(user);
  try {
    std::lock_guard<std::mutex> guard(c->lock);
    c->visits[ray].assign(visits, visits + count);
    c->calls[ray]++;
    c->failed[ray] = error != nullptr;
  } catch (...) {
    std::abort();
  }
}

// Defined in seed_second_unit.cpp, which includes the drop-in's headers too (they must link
// from several translation units): the seed document's first example's voxel count.
std::size_t seed_example_voxels_elsewhere();

int main() {
  // A physics grid with a hollow core and a sector: the packets' kernels on a general grid.
  double radial[] = {1.0, 2.5, 4.0, 7.0, 10.0};
  st_grid_desc desc;
  std::memset(&desc, 0, sizeof desc);
  desc.convention = ST_CONVENTION_PHYSICS;
  desc.center[0] = 0.5;
  desc.radial = {ST_AXIS_EXPLICIT, 0.0, 0.0, 4, radial};
  desc.polar = {ST_AXIS_UNIFORM, 0.0, M_PI, 6, nullptr};
  desc.azimuthal = {ST_AXIS_UNIFORM, -1.0, 3.5, 9, nullptr};
  st_grid *grid = nullptr;
  CHECK(st_grid_create(&desc, &grid) == ST_OK);
  std::mt19937_64 rng(7);
  check_packets<4, st_ray4>(grid, st_walk4, rng);
  check_packets<8, st_ray8>(grid, st_walk8, rng);
  check_packets<16, st_ray16>(grid, st_walk16, rng);

  // The per-ray callback, on two threads: every ray once, its visits the single walk's.
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<st_ray> rays(500);
  for (auto &r : rays) {
    r = {{15 * u(rng), 15 * u(rng), 15 * u(rng)}, {u(rng), u(rng), u(rng)}, 0.0, INFINITY};
  }
  rays[17].direction[0] = rays[17].direction[1] = rays[17].direction[2] = 0.0;
  Collected collected;
  collected.visits.resize(rays.size());
  collected.calls.assign(rays.size(), 0);
  collected.failed.assign(rays.size(), false);
  CHECK(st_walk_batch_each(grid, rays.data(), rays.size(), "f64x8", 2, collect, &collected) == ST_OK);
  int hits = 0;
  for (std::size_t i = 0; i < rays.size(); i++) {
    CHECK(collected.calls[i] == 1);
    CHECK(collected.failed[i] == (i == 17));
    auto want = walk_one(grid, rays[i]);
    CHECK(same(collected.visits[i].data(), want, collected.visits[i].size()));
    hits += !want.empty();
  }
  CHECK(hits > 100);
  st_grid_destroy(grid);

  // The seed's C++ API: the seed document's two worked examples, in both forms.
  const svr::SphericalVoxelGrid seed(svr::SphereBound{0.0, 0.0, 0.0},
                                     svr::SphereBound{10.0, svr::TAU, svr::TAU}, 4, 4, 4,
                                     BoundVec3(0.0, 0.0, 0.0));
  CHECK(seed.valid() && seed.numRadialSections() == 4 && seed.sphereMaxRadius() == 10.0);
  const Ray first(BoundVec3(-13.0, -13.0, -13.0), FreeVec3(1.0, 1.0, 1.0));
  auto voxels = svr::walkSphericalVolume(first, seed, 0.0, 30.0);
  const int want_first[8][3] = {{1, 2, 2}, {2, 2, 2}, {3, 2, 2}, {4, 2, 2},
                                {4, 0, 0}, {3, 0, 0}, {2, 0, 0}, {1, 0, 0}};
  CHECK(voxels.size() == 8);
  for (std::size_t i = 0; i < voxels.size() && i < 8; i++) {
    CHECK(voxels[i].radial == want_first[i][0] && voxels[i].polar == want_first[i][1] &&
          voxels[i].azimuthal == want_first[i][2]);
  }
  double origin[3] = {-15.0, 15.0, 15.0}, direction[3] = {1.0, -1.0, -1.0};
  double lo[3] = {0.0, 0.0, 0.0}, hi[3] = {10.0, svr::TAU, svr::TAU}, center[3] = {0.0, 0.0, 0.0};
  voxels = svr::walkSphericalVolume(origin, direction, lo, hi, 4, 4, 4, center, 0.01, 30.0);
  const int want_second[8][3] = {{1, 1, 1}, {2, 1, 1}, {3, 1, 1}, {4, 1, 1},
                                 {4, 3, 3}, {3, 3, 3}, {2, 3, 3}, {1, 3, 3}};
  CHECK(voxels.size() == 8);
  for (std::size_t i = 0; i < voxels.size() && i < 8; i++) {
    CHECK(voxels[i].radial == want_second[i][0] && voxels[i].polar == want_second[i][1] &&
          voxels[i].azimuthal == want_second[i][2]);
  }
  // The seed's tie rule: along the x axis with 8 polar sections, polar 3 then 0 (the seed
  // suite's test_ray_direction_travels_along_X_axis).
  double x_origin[3] = {-15.0, 0.0, 0.0}, x_direction[3] = {1.0, 0.0, 0.0};
  voxels = svr::walkSphericalVolume(x_origin, x_direction, lo, hi, 4, 8, 4, center, 0.0, 30.0);
  CHECK(voxels.size() == 8 && voxels[0].polar == 3 && voxels[0].azimuthal == 1 &&
        voxels[7].polar == 0 && voxels[7].radial == 1);
  // A grid the library rejects walks nothing and says why.
  const svr::SphericalVoxelGrid empty(svr::SphereBound{0.0, 0.0, 0.0},
                                      svr::SphereBound{10.0, svr::TAU, svr::TAU}, 0, 4, 4,
                                      BoundVec3(0.0, 0.0, 0.0));
  CHECK(!empty.valid() && !empty.error().empty());
  CHECK(svr::walkSphericalVolume(first, empty, 0.0, 30.0).empty());
  CHECK(seed_example_voxels_elsewhere() == 8);
  // The seed's Ray helpers.
  CHECK(first.NonZeroDirectionIndex() == X_DIRECTION);
  CHECK(first.timeOfIntersectionAt(Vec3(0.0, 0.0, 0.0)) == 13.0);
  CHECK(first.pointAtParameter(13.0) == BoundVec3(0.0, 0.0, 0.0));

  if (failures) {
    std::fprintf(stderr, "%d checks failed\n", failures);
    return 1;
  }
  std::printf("capi packets and seed drop-in: all checks passed\n");
  return 0;
}
