#pragma once

// Reads back the controller's --cycle-log (ControllerProcessOptions::cycle_log):
// a "# period_us T" line, a header, then one CSV row per wall-clock cycle
// (period, trigger, deadline_utime, scheduled_utime, start_utime, end_utime,
// overrun, image_utime, detection_recv_utime, detection_handled_utime).

#include <cstdint>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace vsgrasp::test {

/// One cycle of the log, times in microseconds of the wall clock.
struct CycleLogRow {
  std::int64_t period = 0;  // n: the deadline is D_0 + n T
  bool detection = false;   // run by a fresh detection, else by the timer
  std::int64_t deadline = 0, scheduled = 0, start = 0, end = 0;
  bool overrun = false;
  std::int64_t image = 0, recv = 0, handled = 0;  // the detections taken in
};

struct CycleLogFile {
  std::int64_t period_us = 0;  // T
  std::vector<CycleLogRow> rows;
};

/// The log at `path`; period_us 0 and no rows when there is no cycle log there.
inline CycleLogFile ReadCycleLog(const std::string& path) {
  CycleLogFile log;
  std::ifstream f(path);
  std::string line;
  if (!std::getline(f, line) || line.rfind("# period_us ", 0) != 0) return log;
  log.period_us = std::stoll(line.substr(12));
  std::getline(f, line);  // the header
  while (std::getline(f, line)) {
    std::stringstream s(line);
    std::string field[10];
    for (std::string& x : field) std::getline(s, x, ',');
    CycleLogRow r;
    r.period = std::stoll(field[0]);
    r.detection = field[1] == "detection";
    r.deadline = std::stoll(field[2]);
    r.scheduled = std::stoll(field[3]);
    r.start = std::stoll(field[4]);
    r.end = std::stoll(field[5]);
    r.overrun = field[6] == "1";
    r.image = std::stoll(field[7]);
    r.recv = std::stoll(field[8]);
    r.handled = std::stoll(field[9]);
    log.rows.push_back(r);
  }
  return log;
}

}  // namespace vsgrasp::test
