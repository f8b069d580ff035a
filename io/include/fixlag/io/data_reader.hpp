// Streaming reader of the text format: yields records, or whole epochs, on
// demand so that a real-time loop can process data as it is read. Never
// throws; problems come back as Issues and a status.
#pragma once

#include <deque>
#include <fstream>
#include <istream>
#include <limits>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "fixlag/io/issue.hpp"
#include "fixlag/io/line_parser.hpp"
#include "fixlag/common/records.hpp"

namespace fixlag::io {

enum class ReadStatus {
  kOk,          ///< a record / an epoch was produced
  kEndOfInput,  ///< nothing more (lenient mode may have skipped bad lines)
  kError,       ///< unreadable input, or the first problem in strict mode
};

/// Counts of what the reader has seen so far.
struct ReaderStats {
  long lines = 0;            ///< lines read, all kinds
  long pseudoranges = 0;     ///< valid records yielded, per type
  long odometry = 0;
  long imu = 0;
  long points = 0;
  long unknown_lines = 0;    ///< lines of unknown type (skipped)
  std::map<std::string, long> unknown_types;  ///< per unknown type word
  long invalid_lines = 0;    ///< lines skipped because of an issue
  long issues = 0;           ///< all issues, also those not stored
  // Epoch assembly (nextEpoch only):
  long epochs = 0;
  long late_records = 0;      ///< odometry/IMU at or before an already emitted epoch
  long trailing_records = 0;  ///< odometry/IMU after the last epoch
  long points_ignored = 0;    ///< point3 lines in a measurement file
  long out_of_sequence = 0;   ///< lines dropped for a corrupted time that later lines disproved
};

class DataReader {
 public:
  /// Reads from a file; check ok() / error() for whether it opened.
  explicit DataReader(const std::string& path, ReaderOptions options = {});
  /// Reads from a caller-owned stream that must outlive the reader.
  DataReader(std::istream& in, std::string name, ReaderOptions options = {});

  DataReader(const DataReader&) = delete;
  DataReader& operator=(const DataReader&) = delete;
  DataReader(DataReader&&) noexcept;
  DataReader& operator=(DataReader&&) noexcept;
  ~DataReader();

  /// The next valid record of any type, in file order. Use either next() or
  /// nextEpoch() on one reader, not both. A record whose time rises is
  /// yielded once the next line of its type, or a line of another type at or
  /// after its time, shows it in sequence (a time that runs ahead of the lines
  /// on both sides of it is a corrupted one: skipped and reported). A step
  /// that many later lines contradict (ReaderOptions::resequence_after) may
  /// already have been yielded by next(); the issue names its line and
  /// nextEpoch() drops it.
  ReadStatus next(Record& out) noexcept;

  /// The next epoch: all pseudoranges of the next timestamp, plus the
  /// odometry/IMU records with time in (previous epoch, this epoch]. An epoch
  /// is complete as soon as a record with a later time (of any type) or the
  /// end of input is read, so it is delivered without waiting for the next
  /// epoch's pseudoranges.
  ReadStatus nextEpoch(Epoch& out) noexcept;

  /// False once the reader hit an error (unopenable file, strict-mode issue).
  bool ok() const { return !error_.has_value(); }
  /// The problem that stopped the reader.
  const std::optional<Issue>& error() const { return error_; }
  /// The same as a Status: success while ok(), else error()->toStatus().
  Status status() const { return error_ ? error_->toStatus() : Status::success(); }
  /// Problems found so far (lenient mode: the skipped lines), at most
  /// ReaderOptions::max_stored_issues of them.
  const std::vector<Issue>& issues() const { return issues_; }
  const ReaderStats& stats() const { return stats_; }
  const std::string& name() const { return name_; }

 private:
  /// Records the issue; in strict mode it becomes the error. Returns true if
  /// reading may go on.
  bool report(Issue issue);
  /// Passes a record on in time order (yield), holds it back, or reports it.
  void checkTimeOrder(Record& record, const std::string& type, int line);
  void reportHeld(const std::string& type);
  void countYielded(const Record& record);
  /// Applies a retraction from next() to the epoch being assembled.
  void dropRetracted(Epoch& epoch, bool& open);

  std::unique_ptr<std::ifstream> owned_;
  std::istream* in_ = nullptr;
  std::string name_;
  ReaderOptions options_;
  std::optional<Issue> error_;
  std::vector<Issue> issues_;
  ReaderStats stats_;
  int line_number_ = 0;
  std::string buffer_;

  // Time order per record type, to detect time going backwards.
  struct HeldRecord {
    Record record;
    int line = 0;
  };
  struct TypeClock {
    double last = -std::numeric_limits<double>::infinity();  // the latest time passed on
    double before_step = -std::numeric_limits<double>::infinity();  // `last` before its latest rise
    int step_line = 0;      // the line of that rise
    long since_step = 0;    // records yielded since then
    std::vector<HeldRecord> held;  // lines that go on from before_step
    std::optional<HeldRecord> tentative;  // a rise awaiting the line after it
    double largest_step = 0;              // largest rise passed on
  };
  void confirmTentative(TypeClock& clock);
  /// Queues a record to be yielded (and confirms what it vouches for).
  void yield(Record record);
  /// At the end of input: settles tentative and held records.
  void endOfInput();
  bool at_end_ = false;
  std::map<std::string, TypeClock> clocks_;
  std::deque<Record> replay_;  // records in sequence, yielded in this order (every record passes here)
  struct Retraction {
    int kind = 0;  // Record index: 0 pseudorange, 1 odometry, 2 imu
    int from_line = 0;
  };
  std::optional<Retraction> retraction_;

  // Epoch assembly state.
  std::optional<Record> lookahead_;
  std::vector<OdometryRecord> pending_odometry_;
  std::vector<ImuRecord> pending_imu_;
  double last_epoch_time_ = -std::numeric_limits<double>::infinity();
};

}  // namespace fixlag::io
