// LAZ vs LAS read speed: points per second through io::LasReader (the
// ingest path: decode + parse into LasPoint batches) for each LAZ file and
// its uncompressed twin, on the LASzip-written twins of
// ../shared/data/las-formats and on the AHN3 Delft crops compressed by the
// test encoder (tests/support/laz_encoder.h; LASzip-compatible point10 v2 /
// gpstime11 v2 streams). Each measurement repeats the whole read until at
// least 0.5 s of CPU time have passed and reports the best pass, timed in
// this process's CPU time (the bench machine is shared: wall time would
// count other processes' turns).
//   laz_bench

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <ctime>
#include <fstream>
#include <string>
#include <vector>

#include "core/io/las_reader.h"
#include "tests/support/laz_encoder.h"

using namespace vantage;

namespace {

std::string Shared(const std::string& rel) {
  return std::string(VANTAGE_SHARED_DATA) + "/" + rel;
}

std::string Bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)),
                     std::istreambuf_iterator<char>());
}

// Best-of points per second reading `path` completely; -1 on error.
double PointsPerSecond(const std::string& path, uint64_t* points) {
  double best = 1e30;
  double spent = 0;
  std::vector<io::LasPoint> batch;
  while (spent < 0.5) {
    const std::clock_t start = std::clock();
    auto r = io::LasReader::Open(path);
    if (!r.ok()) {
      std::fprintf(stderr, "%s: %s\n", path.c_str(),
                   r.status().ToString().c_str());
      return -1;
    }
    uint64_t n = 0;
    while (true) {
      batch.clear();
      auto got = (*r)->ReadBatch(1 << 16, &batch);
      if (!got.ok()) {
        std::fprintf(stderr, "%s: %s\n", path.c_str(),
                     got.status().ToString().c_str());
        return -1;
      }
      if (*got == 0) break;
      n += *got;
    }
    const double s = static_cast<double>(std::clock() - start) / CLOCKS_PER_SEC;
    best = std::min(best, s);
    spent += s;
    *points = n;
  }
  return static_cast<double>(*points) / best;
}

void Compare(const char* name, const std::string& laz, const std::string& las) {
  uint64_t n_laz = 0, n_las = 0;
  const double a = PointsPerSecond(laz, &n_laz);
  const double b = PointsPerSecond(las, &n_las);
  const double laz_bytes = static_cast<double>(Bytes(laz).size());
  const double las_bytes = static_cast<double>(Bytes(las).size());
  std::printf(
      "%-26s points %7llu | LAZ %8.0f KB %6.2f Mpts/s | LAS %8.0f KB %7.2f "
      "Mpts/s | size %.2fx smaller, read %.1fx slower%s\n",
      name, static_cast<unsigned long long>(n_laz), laz_bytes / 1024, a / 1e6,
      las_bytes / 1024, b / 1e6, las_bytes / laz_bytes, b / a,
      n_laz == n_las ? "" : "  POINT COUNTS DIFFER");
}

}  // namespace

int main() {
  Compare("simple (1.2, fmt 3)", Shared("las-formats/simple.laz"),
          Shared("las-formats/simple.las"));
  Compare("1_4_w_evlr (1.4, fmt 6)", Shared("las-formats/1_4_w_evlr.laz"),
          Shared("las-formats/1_4_w_evlr.las"));
  for (const char* rel : {"ahn3-delft/ahn3_crop_84880_447480_100m.las",
                          "ahn3-delft/ahn3_cropped_2.las"}) {
    const std::string las = Shared(rel);
    auto laz = testing::EncodeLaz(Bytes(las));
    if (!laz.ok()) {
      std::fprintf(stderr, "%s: %s\n", rel, laz.status().ToString().c_str());
      return 1;
    }
    const std::string tmp =
        std::string("/tmp/laz_bench_") + std::to_string(::getpid()) + ".laz";
    std::ofstream(tmp, std::ios::binary) << *laz;
    const std::string name = std::string(rel).substr(11, 22) + " (enc)";
    Compare(name.c_str(), tmp, las);
    std::remove(tmp.c_str());
  }
  return 0;
}
