#include "fixlag/io/data_reader.hpp"

#include <algorithm>
#include <cstdio>
#include <exception>
#include <istream>
#include <streambuf>

namespace fixlag::io {
namespace {

std::string formatTime(double t) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.9g", t);
  return buf;
}

// Moves the records with time <= t out of `pending` (kept in file order,
// which is time order per type) into `out`; those at or before `previous`
// arrived too late for their epoch and are only counted.
template <typename R>
void takeUpTo(std::vector<R>& pending, double previous, double t, std::vector<R>& out,
              long& late) {
  std::size_t n = 0;
  while (n < pending.size() && pending[n].time <= t) {
    if (pending[n].time > previous) {
      out.push_back(pending[n]);
    } else {
      ++late;
    }
    ++n;
  }
  pending.erase(pending.begin(), pending.begin() + static_cast<std::ptrdiff_t>(n));
}

}  // namespace

DataReader::DataReader(const std::string& path, ReaderOptions options)
    : name_(path), options_(options) {
  try {
    owned_ = std::make_unique<std::ifstream>(path);
  } catch (const std::exception&) {
    owned_.reset();
  }
  if (!owned_ || !owned_->is_open()) {
    error_ = Issue{path, 0, "", 0, "cannot open the file for reading"};
    return;
  }
  in_ = owned_.get();
}

DataReader::DataReader(std::istream& in, std::string name, ReaderOptions options)
    : in_(&in), name_(std::move(name)), options_(options) {}

DataReader::DataReader(DataReader&&) noexcept = default;
DataReader& DataReader::operator=(DataReader&&) noexcept = default;
DataReader::~DataReader() = default;

bool DataReader::report(Issue issue) {
  ++stats_.issues;
  if (options_.strict) {
    error_ = std::move(issue);
    return false;
  }
  ++stats_.invalid_lines;
  if (issues_.size() < options_.max_stored_issues) issues_.push_back(std::move(issue));
  return true;
}

bool DataReader::checkTimeOrder(Record& record, const std::string& type, int line) {
  TypeClock& c = clocks_[type];
  const double t = recordTime(record);
  if (t >= c.last) {
    if (!c.held.empty()) reportHeld(type);  // the step was real: the held lines are late
    if (t > c.last) {
      c.before_step = c.last;
      c.step_line = line;
      c.since_step = 0;
      c.last = t;
    }
    ++c.since_step;
    return true;
  }
  const bool goes_on = options_.resequence_after > 0 && !options_.strict && t >= c.before_step &&
                       (c.held.empty() || t >= recordTime(c.held.back().record));
  if (!goes_on) {
    report(Issue{name_, line, "time", 2,
                 "time goes backwards: " + formatTime(t) + " after " + formatTime(c.last) +
                     " in an earlier " + type + " line"});
    return false;
  }
  c.held.push_back(HeldRecord{std::move(record), line});
  if (c.held.size() < static_cast<std::size_t>(options_.resequence_after)) return false;

  // Enough lines go on from before the step: the step was the corrupted time.
  report(Issue{name_, c.step_line, "time", 2,
               "time " + formatTime(c.last) + " is out of sequence: the next " +
                   std::to_string(c.held.size()) + " " + type + " lines go on from " +
                   formatTime(c.before_step) + ", so its line is skipped"});
  const int kind = static_cast<int>(c.held.front().record.index());
  retraction_ = Retraction{kind, c.step_line};
  stats_.invalid_lines += c.since_step - 1;  // report() counted one
  stats_.out_of_sequence += c.since_step;
  long& yielded = kind == 0 ? stats_.pseudoranges : kind == 1 ? stats_.odometry : stats_.imu;
  yielded -= c.since_step;

  // Rebuild the clock from the held lines, which are yielded next.
  c.last = -std::numeric_limits<double>::infinity();
  const double before = c.before_step;
  for (HeldRecord& h : c.held) {
    const double th = recordTime(h.record);
    if (th > c.last) {
      c.before_step = c.last > before ? c.last : before;
      c.step_line = h.line;
      c.since_step = 0;
      c.last = th;
    }
    ++c.since_step;
    replay_.push_back(std::move(h.record));
  }
  c.held.clear();
  return false;
}

void DataReader::reportHeld(const std::string& type) {
  TypeClock& c = clocks_[type];
  for (const HeldRecord& h : c.held) {
    report(Issue{name_, h.line, "time", 2,
                 "time goes backwards: " + formatTime(recordTime(h.record)) + " after " +
                     formatTime(c.last) + " in an earlier " + type + " line"});
  }
  c.held.clear();
}

void DataReader::countYielded(const Record& record) {
  switch (record.index()) {
    case 0: ++stats_.pseudoranges; break;
    case 1: ++stats_.odometry; break;
    case 2: ++stats_.imu; break;
    default: ++stats_.points; break;
  }
}

void DataReader::dropRetracted(Epoch& epoch, bool& open) {
  if (!retraction_) return;
  const Retraction r = *retraction_;
  retraction_.reset();
  const auto drop = [&r](auto& records) {
    records.erase(std::remove_if(records.begin(), records.end(),
                                 [&r](const auto& x) { return x.line >= r.from_line; }),
                  records.end());
  };
  if (r.kind == 0 && open) {
    drop(epoch.pseudoranges);
    if (epoch.pseudoranges.empty()) {
      open = false;
      epoch = Epoch{};
    }
  } else if (r.kind == 1) {
    drop(pending_odometry_);
  } else if (r.kind == 2) {
    drop(pending_imu_);
  }
}

namespace {

// One line, ended by "\n", "\r\n" or a lone "\r" (classic Mac files would
// otherwise read as one line). Sets eof (and fail when nothing was read).
bool readLine(std::istream& in, std::string& line) {
  line.clear();
  std::streambuf* sb = in.rdbuf();
  if (!sb) {
    in.setstate(std::ios::badbit);
    return false;
  }
  using Traits = std::char_traits<char>;
  for (bool any = false;; any = true) {
    const Traits::int_type c = sb->sbumpc();
    if (Traits::eq_int_type(c, Traits::eof())) {
      in.setstate(any ? std::ios::eofbit : std::ios::eofbit | std::ios::failbit);
      return any;
    }
    if (c == '\n') return true;
    if (c == '\r') {
      if (Traits::eq_int_type(sb->sgetc(), Traits::to_int_type('\n'))) sb->sbumpc();
      return true;
    }
    line.push_back(Traits::to_char_type(c));
  }
}

}  // namespace

ReadStatus DataReader::next(Record& out) noexcept {
  try {
    while (true) {
      if (error_) return ReadStatus::kError;
      if (!replay_.empty()) {
        out = std::move(replay_.front());
        replay_.erase(replay_.begin());
        countYielded(out);
        return ReadStatus::kOk;
      }
      if (!in_ || !readLine(*in_, buffer_)) {
        if (in_ && in_->bad()) {
          error_ = Issue{name_, line_number_, "", 0, "read error"};
          return ReadStatus::kError;
        }
        for (auto& [type, clock] : clocks_) {
          if (!clock.held.empty()) reportHeld(type);
        }
        return ReadStatus::kEndOfInput;
      }
      ++line_number_;
      ++stats_.lines;
      ParsedLine parsed = parseLine(buffer_, name_, line_number_);
      switch (parsed.kind) {
        case ParsedLine::Kind::kEmpty:
          continue;
        case ParsedLine::Kind::kUnknown:
          ++stats_.unknown_lines;
          ++stats_.unknown_types[parsed.type];
          continue;
        case ParsedLine::Kind::kInvalid:
          if (!report(std::move(parsed.issue))) return ReadStatus::kError;
          continue;
        case ParsedLine::Kind::kRecord:
          break;
      }
      if (!checkTimeOrder(parsed.record, parsed.type, line_number_)) {
        if (error_) return ReadStatus::kError;
        continue;
      }
      countYielded(parsed.record);
      out = std::move(parsed.record);
      return ReadStatus::kOk;
    }
  } catch (const std::exception& e) {  // allocation failure and the like
    error_ = Issue{name_, line_number_, "", 0, std::string("internal error: ") + e.what()};
    return ReadStatus::kError;
  }
}

ReadStatus DataReader::nextEpoch(Epoch& out) noexcept {
  try {
    out = Epoch{};
    bool open = false;
    while (true) {
      if (error_) return ReadStatus::kError;
      Record r;
      if (lookahead_) {
        r = std::move(*lookahead_);
        lookahead_.reset();
      } else {
        const ReadStatus st = next(r);
        if (st == ReadStatus::kError) return st;
        if (st == ReadStatus::kEndOfInput) break;
        dropRetracted(out, open);
      }
      if (const auto* pr = std::get_if<PseudorangeRecord>(&r)) {
        if (!open) {
          if (pr->time <= last_epoch_time_) {
            // Same time as an epoch already delivered: a record with a later
            // time came in between, so this one is too late to join it.
            --stats_.pseudoranges;
            if (!report(Issue{name_, pr->line, "time", 2,
                              "pseudorange for t=" + formatTime(pr->time) +
                                  " after its epoch was completed by a later record"}))
              return ReadStatus::kError;
            continue;
          }
          open = true;
          out.time = pr->time;
          out.pseudoranges.push_back(*pr);
        } else if (pr->time == out.time) {
          out.pseudoranges.push_back(*pr);
        } else {  // a later time (next() rejects earlier ones): epoch complete
          lookahead_ = std::move(r);
          break;
        }
      } else if (const auto* od = std::get_if<OdometryRecord>(&r)) {
        pending_odometry_.push_back(*od);
        if (open && od->time > out.time) break;
      } else if (const auto* im = std::get_if<ImuRecord>(&r)) {
        pending_imu_.push_back(*im);
        if (open && im->time > out.time) break;
      } else {
        ++stats_.points_ignored;
      }
    }
    if (!open) {
      stats_.trailing_records += static_cast<long>(pending_odometry_.size() + pending_imu_.size());
      pending_odometry_.clear();
      pending_imu_.clear();
      return error_ ? ReadStatus::kError : ReadStatus::kEndOfInput;
    }
    takeUpTo(pending_odometry_, last_epoch_time_, out.time, out.odometry, stats_.late_records);
    takeUpTo(pending_imu_, last_epoch_time_, out.time, out.imu, stats_.late_records);
    last_epoch_time_ = out.time;
    ++stats_.epochs;
    return ReadStatus::kOk;
  } catch (const std::exception& e) {
    error_ = Issue{name_, line_number_, "", 0, std::string("internal error: ") + e.what()};
    return ReadStatus::kError;
  }
}

}  // namespace fixlag::io
