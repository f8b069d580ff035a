#include "fixlag/io/data_reader.hpp"

#include <algorithm>
#include <cmath>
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

// A rise in time is only taken once the next line of its type (or a line of
// another type at or after it) shows it in sequence; until then it is the
// tentative record. See ReaderOptions::resequence_after for the rest.
void DataReader::checkTimeOrder(Record& record, const std::string& type, int line) {
  TypeClock& c = clocks_[type];
  const double t = recordTime(record);
  if (c.tentative) {
    const double tt = recordTime(c.tentative->record);
    if (t >= tt) {
      confirmTentative(c);
    } else if (t >= c.last) {
      // It ran ahead of the lines on both sides of it.
      const HeldRecord bad = std::move(*c.tentative);
      c.tentative.reset();
      const std::string around = std::isfinite(c.last) ? "lines around it (" + formatTime(c.last) + " before, " +
                                                             formatTime(t) + " after)"
                                                       : "line after it (" + formatTime(t) + ")";
      if (!report(Issue{name_, bad.line, "time", 2,
                        "time " + formatTime(tt) + " runs ahead of the " + type + " " + around +
                            ", so its line is skipped"}))
        return;
      ++stats_.out_of_sequence;
    }
    // Else it is behind what was passed on too: judged below, the tentative
    // record kept (unless the lines behind show that step wrong as well).
  }
  if (t > c.last) {
    if (!c.held.empty()) reportHeld(type);  // the step was real: the held lines are late
    c.tentative = HeldRecord{std::move(record), line};
    return;
  }
  if (t == c.last) {
    if (!c.held.empty()) reportHeld(type);
    ++c.since_step;
    yield(std::move(record));
    return;
  }
  const bool goes_on = options_.resequence_after > 0 && !options_.strict && t >= c.before_step &&
                       (c.held.empty() || t >= recordTime(c.held.back().record));
  if (!goes_on) {
    report(Issue{name_, line, "time", 2,
                 "time goes backwards: " + formatTime(t) + " after " + formatTime(c.last) +
                     " in an earlier " + type + " line"});
    return;
  }
  c.held.push_back(HeldRecord{std::move(record), line});
  if (c.held.size() < static_cast<std::size_t>(options_.resequence_after)) return;

  // Enough lines go on from before the step: the step was the corrupted time,
  // and a tentative record beyond it too.
  if (c.tentative) {
    report(Issue{name_, c.tentative->line, "time", 2,
                 "time " + formatTime(recordTime(c.tentative->record)) + " runs ahead of the " + type +
                     " lines around it, so its line is skipped"});
    ++stats_.out_of_sequence;
    c.tentative.reset();
  }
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
  c.last = c.before_step;
  c.since_step = 0;
  std::vector<HeldRecord> held = std::move(c.held);
  c.held.clear();
  for (HeldRecord& h : held) {
    const double th = recordTime(h.record);
    if (th > c.last) {
      c.before_step = c.last;
      c.step_line = h.line;
      c.since_step = 0;
      c.last = th;
    }
    ++c.since_step;
    yield(std::move(h.record));
  }
}

void DataReader::confirmTentative(TypeClock& c) {
  HeldRecord h = std::move(*c.tentative);
  c.tentative.reset();
  const double t = recordTime(h.record);
  if (std::isfinite(c.last)) c.largest_step = std::max(c.largest_step, t - c.last);
  c.before_step = c.last;
  c.last = t;
  c.step_line = h.line;
  c.since_step = 1;
  yield(std::move(h.record));
}

void DataReader::yield(Record record) {
  // A record in sequence also vouches for the tentative records of other
  // types that are not after it (an outlier running ahead never is).
  const double t = recordTime(record);
  for (auto& [type, clock] : clocks_)
    if (clock.tentative && recordTime(clock.tentative->record) <= t) confirmTentative(clock);
  replay_.push_back(std::move(record));
}

void DataReader::endOfInput() {
  for (auto& [type, c] : clocks_) {
    if (c.tentative) {
      // Nothing came after it: take it unless its rise dwarfs every rise
      // before it (a last line of 1e300, or 2827.99 for 282.799).
      const double t = recordTime(c.tentative->record);
      const double rise = t - c.last;
      if (c.largest_step > 0 && std::isfinite(c.last) && !(rise <= 10.0 * c.largest_step + 1.0)) {
        const int line = c.tentative->line;
        c.tentative.reset();
        report(Issue{name_, line, "time", 2,
                     "time " + formatTime(t) + " of the last " + type + " line is " + formatTime(rise) +
                         " after the line before it, far beyond any step before (" + formatTime(c.largest_step) +
                         "), so its line is skipped"});
        ++stats_.out_of_sequence;
      } else {
        confirmTentative(c);
      }
    }
    if (!c.held.empty()) reportHeld(type);
  }
  at_end_ = true;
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
        replay_.pop_front();
        countYielded(out);
        return ReadStatus::kOk;
      }
      if (!in_ || !readLine(*in_, buffer_)) {
        if (in_ && in_->bad()) {
          error_ = Issue{name_, line_number_, "", 0, "read error"};
          return ReadStatus::kError;
        }
        if (!at_end_) {
          endOfInput();
          if (error_) return ReadStatus::kError;
          continue;  // what the end let through is in replay_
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
      // Records leave through replay_, in sequence (checkTimeOrder may hold one back).
      checkTimeOrder(parsed.record, parsed.type, line_number_);
      if (error_) return ReadStatus::kError;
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
