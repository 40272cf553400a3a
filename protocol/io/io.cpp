#include "io.hpp"

#include <sys/resource.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <iostream>
#include <sstream>
#include <stdexcept>

namespace fsi::io {
namespace fs = std::filesystem;

void write_file_atomic(const fs::path& path, const std::string& text) {
  if (path.has_parent_path()) fs::create_directories(path.parent_path());
  const fs::path tmp = path.string() + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw std::runtime_error("cannot write " + tmp.string() + " (check the output directory is writable)");
    out.write(text.data(), std::streamsize(text.size()));
    if (!out) throw std::runtime_error("write failed for " + tmp.string() + " (disk full?)");
  }
  fs::rename(tmp, path);
}

namespace {
// VTK XML "binary" inline data: base64 of (uint64 byte count + payload), header_type="UInt64".
std::string base64(const unsigned char* p, std::size_t n) {
  static const char* tbl = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((n + 2) / 3 * 4);
  std::size_t i = 0;
  for (; i + 2 < n; i += 3) {
    const std::uint32_t v = (p[i] << 16) | (p[i + 1] << 8) | p[i + 2];
    out += tbl[(v >> 18) & 63]; out += tbl[(v >> 12) & 63]; out += tbl[(v >> 6) & 63]; out += tbl[v & 63];
  }
  if (i < n) {
    std::uint32_t v = p[i] << 16;
    if (i + 1 < n) v |= p[i + 1] << 8;
    out += tbl[(v >> 18) & 63]; out += tbl[(v >> 12) & 63];
    out += (i + 1 < n) ? tbl[(v >> 6) & 63] : '=';
    out += '=';
  }
  return out;
}

template <class T>
std::string encode(std::span<const T> v) {
  std::vector<unsigned char> bytes(8 + v.size_bytes());
  const std::uint64_t n = v.size_bytes();
  std::memcpy(bytes.data(), &n, 8);
  if (!v.empty()) std::memcpy(bytes.data() + 8, v.data(), v.size_bytes());
  return base64(bytes.data(), bytes.size());
}

void data_array(std::ostringstream& s, const std::string& name, int comps, std::span<const double> v) {
  // ParaView wants 3-component vectors; pad 2D vectors with z = 0.
  if (comps == 2) {
    std::vector<double> v3(v.size() / 2 * 3, 0.0);
    for (std::size_t k = 0; k < v.size() / 2; ++k) { v3[3 * k] = v[2 * k]; v3[3 * k + 1] = v[2 * k + 1]; }
    s << "<DataArray type=\"Float64\" Name=\"" << name << "\" NumberOfComponents=\"3\" format=\"binary\">"
      << encode(std::span<const double>(v3)) << "</DataArray>\n";
    return;
  }
  s << "<DataArray type=\"Float64\" Name=\"" << name << "\" NumberOfComponents=\"" << comps
    << "\" format=\"binary\">" << encode(v) << "</DataArray>\n";
}

void field_data_time(std::ostringstream& s, double time) {
  s << "<FieldData><DataArray type=\"Float64\" Name=\"TimeValue\" NumberOfTuples=\"1\" format=\"ascii\">"
    << time << "</DataArray></FieldData>\n";
}

void check_arrays(const std::vector<VtkArray>& arrays, std::size_t count, const fs::path& path) {
  for (auto& a : arrays)
    if (a.values.size() != count * std::size_t(a.components))
      throw std::logic_error("VTK array '" + a.name + "' for " + path.string() + " has " +
                             std::to_string(a.values.size()) + " values, expected " +
                             std::to_string(count * a.components));
}
}  // namespace

void write_vtr(const fs::path& path, std::span<const double> xn, std::span<const double> yn,
               const std::vector<VtkArray>& point_data, const std::vector<VtkArray>& cell_data, double time) {
  const std::size_t nx = xn.size(), ny = yn.size();
  check_arrays(point_data, nx * ny, path);
  check_arrays(cell_data, (nx - 1) * (ny - 1), path);
  std::ostringstream s;
  s.precision(17);
  s << "<?xml version=\"1.0\"?>\n<VTKFile type=\"RectilinearGrid\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n"
    << "<RectilinearGrid WholeExtent=\"0 " << nx - 1 << " 0 " << ny - 1 << " 0 0\">\n";
  field_data_time(s, time);
  s << "<Piece Extent=\"0 " << nx - 1 << " 0 " << ny - 1 << " 0 0\">\n<PointData>\n";
  for (auto& a : point_data) data_array(s, a.name, a.components, a.values);
  s << "</PointData>\n<CellData>\n";
  for (auto& a : cell_data) data_array(s, a.name, a.components, a.values);
  s << "</CellData>\n<Coordinates>\n";
  const double z = 0.0;
  data_array(s, "x", 1, xn);
  data_array(s, "y", 1, yn);
  data_array(s, "z", 1, std::span<const double>(&z, 1));
  s << "</Coordinates>\n</Piece>\n</RectilinearGrid>\n</VTKFile>\n";
  write_file_atomic(path, s.str());
}

void write_vtp(const fs::path& path, std::span<const double> xy, const std::vector<VtkArray>& point_data, double time,
               std::span<const int> line_pairs) {
  const std::size_t n = xy.size() / 2;
  check_arrays(point_data, n, path);
  std::ostringstream s;
  s.precision(17);
  const std::size_t nlines = line_pairs.size() / 2;
  s << "<?xml version=\"1.0\"?>\n<VTKFile type=\"PolyData\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n<PolyData>\n";
  field_data_time(s, time);
  s << "<Piece NumberOfPoints=\"" << n << "\" NumberOfVerts=\"" << n << "\" NumberOfLines=\"" << nlines
    << "\" NumberOfStrips=\"0\" NumberOfPolys=\"0\">\n<PointData>\n";
  for (auto& a : point_data) data_array(s, a.name, a.components, a.values);
  s << "</PointData>\n<Points>\n";
  data_array(s, "Points", 2, xy);
  s << "</Points>\n<Verts>\n";
  std::vector<std::int64_t> conn(n), offs(n);
  for (std::size_t k = 0; k < n; ++k) { conn[k] = std::int64_t(k); offs[k] = std::int64_t(k + 1); }
  s << "<DataArray type=\"Int64\" Name=\"connectivity\" format=\"binary\">" << encode(std::span<const std::int64_t>(conn)) << "</DataArray>\n"
    << "<DataArray type=\"Int64\" Name=\"offsets\" format=\"binary\">" << encode(std::span<const std::int64_t>(offs)) << "</DataArray>\n</Verts>\n<Lines>\n";
  std::vector<std::int64_t> lc(line_pairs.begin(), line_pairs.end()), lo(nlines);
  for (std::size_t k = 0; k < nlines; ++k) lo[k] = std::int64_t(2 * (k + 1));
  s << "<DataArray type=\"Int64\" Name=\"connectivity\" format=\"binary\">" << encode(std::span<const std::int64_t>(lc)) << "</DataArray>\n"
    << "<DataArray type=\"Int64\" Name=\"offsets\" format=\"binary\">" << encode(std::span<const std::int64_t>(lo)) << "</DataArray>\n</Lines>\n";
  s << "</Piece>\n</PolyData>\n</VTKFile>\n";
  write_file_atomic(path, s.str());
}

// The frame folder is made with the first frame (write_file_atomic), so a series that never
// writes one leaves no empty folder behind.
PvdSeries::PvdSeries(fs::path dir, std::string name) : dir_(std::move(dir)), name_(std::move(name)) {}

fs::path PvdSeries::next_frame(const std::string& ext, const std::string& suffix) const {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%06d", int(entries_.size()));
  return dir_ / name_ / (name_ + suffix + "_" + buf + ext);
}

void PvdSeries::add(const fs::path& frame, double time) {
  entries_.emplace_back(fs::relative(frame, dir_).string(), time);
  write_collection();
}

// DIR/NAME.pvd listing every frame (written whole, atomically, after each change)
void PvdSeries::write_collection() const {
  std::ostringstream s;
  s.precision(17);
  s << "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"1.0\" byte_order=\"LittleEndian\">\n<Collection>\n";
  for (auto& [file, t] : entries_) s << "  <DataSet timestep=\"" << t << "\" part=\"0\" file=\"" << file << "\"/>\n";
  s << "</Collection>\n</VTKFile>\n";
  write_file_atomic(dir_ / (name_ + ".pvd"), s.str());
}

std::string PvdSeries::entries_text() const {
  std::string s;
  char t[40];
  for (auto& [file, time] : entries_) {
    std::snprintf(t, sizeof t, "%.17g", time);
    s += file + "\t" + t + "\n";
  }
  return s;
}

void PvdSeries::resume(const std::string& text) {
  entries_.clear();
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) {
    const auto tab = line.rfind('\t');
    if (tab == std::string::npos) throw std::runtime_error("PvdSeries::resume: malformed frame list line '" + line + "'");
    entries_.emplace_back(line.substr(0, tab), std::strtod(line.c_str() + tab + 1, nullptr));
  }
  // frames the interrupted run wrote after the checkpoint: not part of this series any more
  std::error_code ec;
  for (auto& e : fs::directory_iterator(dir_ / name_, ec)) {
    const std::string rel = fs::relative(e.path(), dir_).string();
    bool listed = false;
    for (auto& [file, time] : entries_) listed |= file == rel;
    if (!listed) fs::remove(e.path(), ec);
  }
  write_collection();
}

std::uint64_t CsvWriter::bytes() const {
  if (!f_) return 0;
  const long n = std::ftell(f_);
  return n < 0 ? 0 : std::uint64_t(n);
}

CsvWriter CsvWriter::resume(const fs::path& path, const std::vector<std::string>& columns, std::uint64_t bytes) {
  std::string h;
  for (std::size_t k = 0; k < columns.size(); ++k) h += (k ? "," : "") + columns[k];
  h += "\n";
  std::error_code ec;
  const auto have = fs::file_size(path, ec);
  if (ec || have < bytes || bytes < h.size())
    throw std::runtime_error("cannot continue " + path.string() + ": it has " + (ec ? std::string("no") : std::to_string(have)) +
                             " bytes, the checkpoint saw " + std::to_string(bytes) + " (replaced or cut after the checkpoint?)");
  {
    std::ifstream in(path, std::ios::binary);
    std::string first(h.size(), '\0');
    in.read(first.data(), std::streamsize(first.size()));
    if (first != h) throw std::runtime_error("cannot continue " + path.string() + ": its header is not the one this run writes");
  }
  fs::resize_file(path, bytes);
  CsvWriter w;
  w.columns_ = columns.size();
  w.f_ = std::fopen(path.c_str(), "a");
  if (!w.f_) throw std::runtime_error("cannot open " + path.string() + " for appending");
  std::fseek(w.f_, 0, SEEK_END);
  return w;
}

CsvWriter CsvWriter::resume(const fs::path& path, std::uint64_t bytes) {
  std::ifstream in(path);
  std::string header;
  if (!in || !std::getline(in, header)) throw std::runtime_error("cannot continue " + path.string() + ": it has no header line");
  std::vector<std::string> cols;
  std::istringstream hs(header);
  for (std::string c; std::getline(hs, c, ',');) cols.push_back(c);
  return resume(path, cols, bytes);
}

CsvWriter::CsvWriter(const fs::path& path, const std::vector<std::string>& columns) : columns_(columns.size()) {
  if (path.has_parent_path()) fs::create_directories(path.parent_path());
  f_ = std::fopen(path.c_str(), "w");
  if (!f_) throw std::runtime_error("cannot open " + path.string() + " for writing (check the output directory)");
  std::string h;
  for (std::size_t k = 0; k < columns.size(); ++k) h += (k ? "," : "") + columns[k];
  h += "\n";
  std::fputs(h.c_str(), f_);
  std::fflush(f_);
}

CsvWriter::~CsvWriter() {
  if (f_) std::fclose(f_);
}
CsvWriter::CsvWriter(CsvWriter&& o) noexcept : f_(o.f_), columns_(o.columns_) { o.f_ = nullptr; }
CsvWriter& CsvWriter::operator=(CsvWriter&& o) noexcept {
  if (this != &o) {
    if (f_) std::fclose(f_);
    f_ = o.f_; columns_ = o.columns_; o.f_ = nullptr;
  }
  return *this;
}

void CsvWriter::row(std::span<const double> values) {
  if (!f_) return;
  if (values.size() != columns_) throw std::logic_error("CSV row has " + std::to_string(values.size()) + " values for " + std::to_string(columns_) + " columns");
  buf_.clear();
  char num[32];
  for (std::size_t k = 0; k < values.size(); ++k) {
    std::snprintf(num, sizeof num, "%.10g", values[k]);
    if (k) buf_ += ',';
    buf_ += num;
  }
  buf_ += '\n';
  std::fwrite(buf_.data(), 1, buf_.size(), f_);  // one write per row: no partial rows on a crash
  std::fflush(f_);
}

Progress::Progress(std::string label, double t_end, double interval_s, double seconds_per_unit)
    : label_(std::move(label)), t_end_(t_end), interval_s_(interval_s), seconds_per_unit_(seconds_per_unit),
      start_(std::chrono::steady_clock::now()), last_(start_) {}

double Progress::elapsed_s() const {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
}

void Progress::update(double t, long step, bool force) {
  const auto now = std::chrono::steady_clock::now();
  if (t_start_ < 0) t_start_ = t;
  if (!force && std::chrono::duration<double>(now - last_).count() < interval_s_) return;
  last_ = now;
  const double el = elapsed_s();
  const double ts = t * seconds_per_unit_, te = t_end_ * seconds_per_unit_;
  char buf[256];
  if (t_end_ > 0) {
    const double frac = (t - t_start_) / std::max(1e-300, t_end_ - t_start_);
    const double eta = frac > 0 ? el * (1 - frac) / frac : 0;
    std::snprintf(buf, sizeof buf, "%st = %.4g s / %.4g s (%.0f%%), step %ld, %.0f steps/s, ETA %d:%02d", label_.c_str(), ts,
                  te, 100 * std::min(1.0, frac), step, step / std::max(el, 1e-9), int(eta) / 60, int(eta) % 60);
  } else {
    std::snprintf(buf, sizeof buf, "%st = %.4g s, step %ld, %.0f steps/s", label_.c_str(), ts, step, step / std::max(el, 1e-9));
  }
  std::cerr << buf << std::endl;
}

void Progress::finish(double t, long step) { update(t, step, true); }

std::string fmt(double v, int precision) {
  std::ostringstream s;
  s.precision(precision);
  s << v;
  return s.str();
}

double process_cpu_time_s() {
  rusage ru{};
  getrusage(RUSAGE_SELF, &ru);
  return ru.ru_utime.tv_sec + ru.ru_stime.tv_sec + 1e-6 * (ru.ru_utime.tv_usec + ru.ru_stime.tv_usec);
}

void PartSummary::write(const fs::path& out_dir, const std::string& name, const std::string& status,
                        const std::string& error, double wall_time_s) const {
  nlohmann::json j = data;
  j["status"] = status;
  if (!error.empty()) j["error"] = error;
  j["wall_time_s"] = wall_time_s;
  j["cpu_time_s"] = process_cpu_time_s();
  if (!j.contains("headline")) j["headline"] = nlohmann::json::object();
  // NaN cannot be represented in JSON: report it as null so the file stays valid.
  write_file_atomic(out_dir / (name + ".summary.json"), j.dump(2) + "\n");
}

}  // namespace fsi::io
