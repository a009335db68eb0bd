// SPDX-License-Identifier: GPL-3.0-or-later
// Binary PLY throughput: writes and reads an N-point cloud with normals (default 10M, 480 MB)
// and compares with a plain read of the same file, so parsing cost shows as the gap to it.
//   bench_io [POINTS] [FILE]     (default 10000000 /tmp/primrecon_bench_io.ply)
// The file is in the page cache after writing, so "raw read" is memory bandwidth, the strictest
// baseline; a cold-cache disk is slower still.
#include "core/random.hpp"
#include "io/io.hpp"

#include <fcntl.h>
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

using namespace primrecon;

namespace {

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// Reads the whole file in 64 MB blocks into one buffer, as the reader does before parsing.
std::size_t raw_read(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDONLY);
  if (fd < 0) std::exit(1);
  const std::size_t size = std::filesystem::file_size(path);
  auto buf = std::make_unique_for_overwrite<char[]>(size);
  std::size_t got = 0;
  for (ssize_t r; (r = ::read(fd, buf.get() + got, std::min<std::size_t>(size - got, 64 << 20))) > 0;) got += std::size_t(r);
  ::close(fd);
  volatile char sink = buf[size / 2];
  (void)sink;
  return got;
}

// User + system CPU seconds of this process: unlike wall time, barely affected by other load.
double cpu_seconds() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return double(u.ru_utime.tv_sec + u.ru_stime.tv_sec) + 1e-6 * double(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

}  // namespace

int main(int argc, char** argv) {
  const std::size_t n = argc > 1 ? std::stoull(argv[1]) : 10'000'000;
  const std::string path = argc > 2 ? argv[2] : "/tmp/primrecon_bench_io.ply";
  PointCloud c;
  c.positions.resize(n);
  c.normals.resize(n);
  Rng rng = make_rng(42);
  for (std::size_t i = 0; i < n; ++i) {
    c.positions[i] = Vec3(uniform01(rng), uniform01(rng), uniform01(rng));
    c.normals[i] = Vec3(uniform01(rng) - 0.5, uniform01(rng) - 0.5, 1.0).normalized();
  }
  constexpr int repeats = 3;
  std::vector<double> write_s, read_s, raw_s, write_cpu, read_cpu, raw_cpu;
  double mb = 0;
  for (int r = 0; r < repeats; ++r) {
    auto t0 = std::chrono::steady_clock::now();
    double c0 = cpu_seconds();
    io::write_point_cloud(path, c);
    write_s.push_back(seconds_since(t0));
    write_cpu.push_back(cpu_seconds() - c0);
    mb = double(std::filesystem::file_size(path)) / 1e6;
    t0 = std::chrono::steady_clock::now();
    c0 = cpu_seconds();
    raw_read(path);
    raw_s.push_back(seconds_since(t0));
    raw_cpu.push_back(cpu_seconds() - c0);
    t0 = std::chrono::steady_clock::now();
    c0 = cpu_seconds();
    const PointCloud back = io::read_point_cloud(path);
    read_s.push_back(seconds_since(t0));
    read_cpu.push_back(cpu_seconds() - c0);
    if (back.size() != n || back.positions[n / 3] != c.positions[n / 3] || back.normals[n - 1] != c.normals[n - 1]) {
      std::fprintf(stderr, "bench_io: read back different data\n");
      return 1;
    }
  }
  std::filesystem::remove(path);
  std::printf("bench_io: %zu points + normals, binary little-endian PLY of doubles, %.1f MB, median of %d\n", n, mb,
              repeats);
  std::printf("                                 wall s      MB/s   CPU s\n");
  std::printf("  write (atomic, temp + rename): %7.3f  %8.1f  %6.3f\n", median(write_s), mb / median(write_s), median(write_cpu));
  std::printf("  read_point_cloud:              %7.3f  %8.1f  %6.3f\n", median(read_s), mb / median(read_s), median(read_cpu));
  std::printf("  raw read of the same file:     %7.3f  %8.1f  %6.3f (page cache)\n", median(raw_s), mb / median(raw_s),
              median(raw_cpu));
  std::printf("  read / raw read, wall: %.2f, CPU: %.2f\n", median(read_s) / median(raw_s), median(read_cpu) / median(raw_cpu));
  return 0;
}
