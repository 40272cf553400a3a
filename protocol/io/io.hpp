// Output every participant shares: ParaView VTK XML files (.vtr, .vtp, .pvd series), CSV time
// series that never hold a partial row, a progress line, and the part summary
// `DIR/<name>.summary.json` (docs/conventions.md). No messaging here.
//
// Files are written to `<path>.tmp` and renamed, so a crash never leaves a half-written frame; the
// .pvd index is rewritten (complete and closed) after every frame.
#pragma once
#include <nlohmann/json.hpp>

#include <chrono>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <span>
#include <string>
#include <vector>

namespace fsi::io {

// Write `text` to `path` atomically (temporary file + rename).
void write_file_atomic(const std::filesystem::path& path, const std::string& text);

// A named array for VTK output: 1 component (scalar) or 2/3 components (vector, interleaved).
struct VtkArray {
  std::string name;
  int components = 1;
  std::span<const double> values;  // size = components × count
};

// Rectilinear grid (.vtr) with point or cell data on a grid given by its node coordinates.
// `cell_data` arrays have (nx_nodes-1)(ny_nodes-1) tuples, `point_data` nx_nodes·ny_nodes, x fastest.
void write_vtr(const std::filesystem::path& path, std::span<const double> x_nodes, std::span<const double> y_nodes,
               const std::vector<VtkArray>& point_data, const std::vector<VtkArray>& cell_data, double time);

// Point cloud (.vtp), optionally with line connectivity (pairs of point indices) for surfaces.
void write_vtp(const std::filesystem::path& path, std::span<const double> xy, const std::vector<VtkArray>& point_data,
               double time, std::span<const int> line_pairs = {});

// A ParaView time series: `<dir>/<name>.pvd` indexing frames in `<dir>/<name>/`.
class PvdSeries {
 public:
  PvdSeries() = default;
  PvdSeries(std::filesystem::path dir, std::string name);
  // Path for the next frame with the given extension (".vtr", ".vtp"); call add() after writing it.
  std::filesystem::path next_frame(const std::string& ext, const std::string& suffix = "") const;
  void add(const std::filesystem::path& frame, double time);  // rewrites the .pvd (complete, closed)
  int frames() const { return int(entries_.size()); }
  bool enabled() const { return !dir_.empty(); }
  // Checkpoint/restart (protocol/checkpoint): the frames so far ("file\ttime\n" per frame, the
  // time with 17 digits), and continuing a series from such a list (rewrites the .pvd; frame
  // files beyond it are deleted, the restarted run writes them again).
  std::string entries_text() const;
  void resume(const std::string& entries_text);

 private:
  void write_collection() const;  // DIR/NAME.pvd
  std::filesystem::path dir_;
  std::string name_;
  std::vector<std::pair<std::string, double>> entries_;
};

// CSV time series: header once, each row written whole and flushed.
class CsvWriter {
 public:
  CsvWriter() = default;
  CsvWriter(const std::filesystem::path& path, const std::vector<std::string>& columns);
  ~CsvWriter();
  CsvWriter(const CsvWriter&) = delete;
  CsvWriter& operator=(const CsvWriter&) = delete;
  CsvWriter(CsvWriter&& o) noexcept;
  CsvWriter& operator=(CsvWriter&& o) noexcept;
  void row(std::span<const double> values);
  void row(std::initializer_list<double> values) { row(std::span<const double>(values.begin(), values.size())); }
  bool is_open() const { return f_ != nullptr; }
  // Checkpoint/restart: the file's length now (whole rows), and reopening it cut back to such a
  // length to append after it (refused when its header is not `columns`).
  std::uint64_t bytes() const;
  static CsvWriter resume(const std::filesystem::path& path, const std::vector<std::string>& columns, std::uint64_t bytes);
  static CsvWriter resume(const std::filesystem::path& path, std::uint64_t bytes);  // the columns of the file's header

 private:
  std::FILE* f_ = nullptr;
  std::size_t columns_ = 0;
  std::string buf_;
};

// "t = 1.23 s / 10 s (12%), step 1234, 456 steps/s, ETA 0:12" to stderr at most every `interval_s`.
// Times are passed in the caller's unit; `seconds_per_unit` turns them into the seconds shown
// (the fluid's T0 = L0/U0; 1 for an SI solver).
class Progress {
 public:
  explicit Progress(std::string label = "", double t_end = 0, double interval_s = 2.0, double seconds_per_unit = 1.0);
  void update(double t, long step, bool force = false);
  void finish(double t, long step);
  double elapsed_s() const;

 private:
  std::string label_;
  double t_end_, interval_s_, seconds_per_unit_;
  std::chrono::steady_clock::time_point start_, last_;
  double t_start_ = -1;
};

// The part summary of one process, written at the end (status "ok") or on failure.
struct PartSummary {
  nlohmann::json data = nlohmann::json::object();
  nlohmann::json& headline() { return data["headline"]; }
  // Fills status/error, wall_time_s, cpu_time_s (this process) and writes DIR/<name>.summary.json.
  void write(const std::filesystem::path& out_dir, const std::string& name, const std::string& status,
             const std::string& error, double wall_time_s) const;
};

// CPU seconds of this process (all threads).
double process_cpu_time_s();

// Wall seconds since `t` (steady clock).
inline double since(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

// A number for a message, `precision` significant digits ("1.5e-05", "0.25").
std::string fmt(double v, int precision = 6);

}  // namespace fsi::io
