#include "fixlag/io/trajectory_writer.hpp"

#include <cstdio>

#include "fixlag/common/geodesy.hpp"

namespace fixlag::io {
namespace {

void append(std::string& s, const char* fmt, double v) {
  char buf[512];  // "%.4f" of 1e308 is 314 characters: no value is ever cut
  std::snprintf(buf, sizeof buf, fmt, v);
  s += buf;
}

void appendOptional(std::string& s, const std::optional<double>& v) {
  s += ',';
  if (v) append(s, "%.4f", *v);
}

}  // namespace

TrajectoryRow makeTrajectoryRow(double t, const Eigen::Vector3d& ecef,
                                const std::optional<Eigen::Vector3d>& truth_ecef,
                                double clock_m, int n_used, int n_downweighted) {
  TrajectoryRow row;
  row.t = t;
  row.ecef = ecef;
  const Geodetic g = ecefToGeodetic(ecef);
  row.lat_deg = degrees(g.lat_rad);
  row.lon_deg = degrees(g.lon_rad);
  row.h_m = g.height_m;
  if (truth_ecef) {
    // The error is expressed in the local frame at the truth point: the
    // reference is the truth, so the frame does not move with the estimate's error.
    const Eigen::Vector3d enu = ecefToEnu(ecef, *truth_ecef);
    row.enu_error = enu;
    row.err_2d = enu.head<2>().norm();
    row.err_3d = enu.norm();
  }
  row.clock_m = clock_m;
  row.n_used = n_used;
  row.n_downweighted = n_downweighted;
  return row;
}

const char* TrajectoryWriter::header() {
  return "t,x,y,z,lat_deg,lon_deg,h_m,e_err,n_err,u_err,err_2d,err_3d,clock_m,n_used,n_downweighted";
}

std::string formatTrajectoryRow(const TrajectoryRow& row) {
  std::string s;
  s.reserve(200);
  append(s, "%.6f", row.t);
  for (int i = 0; i < 3; ++i) {
    s += ',';
    append(s, "%.4f", row.ecef[i]);  // 0.1 mm: far below any GNSS error
  }
  s += ',';
  append(s, "%.9f", row.lat_deg);    // 1e-9 deg is about 0.1 mm
  s += ',';
  append(s, "%.9f", row.lon_deg);
  s += ',';
  append(s, "%.4f", row.h_m);
  for (int i = 0; i < 3; ++i)
    appendOptional(s, row.enu_error ? std::optional<double>((*row.enu_error)[i]) : std::nullopt);
  appendOptional(s, row.err_2d);
  appendOptional(s, row.err_3d);
  s += ',';
  append(s, "%.4f", row.clock_m);
  s += ',' + std::to_string(row.n_used) + ',' + std::to_string(row.n_downweighted);
  return s;
}

TrajectoryWriter::TrajectoryWriter(std::ostream& out) : out_(&out) {
  *out_ << header() << '\n';
}

TrajectoryWriter::TrajectoryWriter(const std::string& path) : file_(path) {
  out_ = &file_;
  if (file_.is_open()) *out_ << header() << '\n';
}

void TrajectoryWriter::write(const TrajectoryRow& row) {
  if (ok()) *out_ << formatTrajectoryRow(row) << '\n';
}

bool TrajectoryWriter::ok() const {
  if (out_ == &file_ && !file_.is_open()) return false;
  return out_->good();
}

void TrajectoryWriter::flush() { out_->flush(); }

}  // namespace fixlag::io
