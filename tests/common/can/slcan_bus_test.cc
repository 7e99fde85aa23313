#include "common/can/slcan_bus.h"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "common/can/candump.h"
#include "common/can/open_can_bus.h"
#include "common/can/slcan_adapter.h"
#include "common/serial/pseudo_terminal.h"

namespace vsgrasp {
namespace {

using std::chrono::milliseconds;

// A USB-CAN adapter and a bus behind a pseudo-terminal's master, in a thread: it
// answers the host's commands as SlcanAdapter says, records them and the frames it
// transmits, and sends the host whatever the test queues with Deliver (raw bytes, so
// a test can also send garbage or split a line across writes).
class AdapterEmulation {
 public:
  explicit AdapterEmulation(PseudoTerminal* pty) : pty_(pty), thread_([this] { Run(); }) {}
  ~AdapterEmulation() {
    stop_ = true;
    thread_.join();
  }

  void Deliver(const std::string& bytes) {
    std::lock_guard<std::mutex> lock(mutex_);
    outgoing_ += bytes;
  }
  void DeliverFrame(const CanFrame& frame) {
    char line[kSlcanMaxFrameChars + 1];
    Deliver(std::string(line, SlcanAdapter::EncodeReceived(frame, line, sizeof(line))));
  }
  // Commands as the host sent them ("C", "S6", "O", "t...").
  std::vector<std::string> commands() {
    std::lock_guard<std::mutex> lock(mutex_);
    return commands_;
  }
  std::vector<std::string> transmitted() {
    std::lock_guard<std::mutex> lock(mutex_);
    return transmitted_;
  }
  // Waits up to 2 s for `n` transmitted frames.
  std::vector<std::string> WaitTransmitted(size_t n) {
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(2);
    while (transmitted().size() < n && std::chrono::steady_clock::now() < deadline) {
      std::this_thread::sleep_for(milliseconds(1));
    }
    return transmitted();
  }
  bool is_open() {
    std::lock_guard<std::mutex> lock(mutex_);
    return adapter_.is_open();
  }

 private:
  void Run() {
    std::string line;
    while (!stop_) {
      std::string out;
      {
        std::lock_guard<std::mutex> lock(mutex_);
        out.swap(outgoing_);
      }
      if (!out.empty()) {
        pty_->master().Write(reinterpret_cast<const uint8_t*>(out.data()), out.size());
      }
      uint8_t buf[64];
      const size_t n = pty_->master().Read(buf, sizeof(buf), milliseconds(2));
      for (size_t i = 0; i < n; ++i) {
        std::lock_guard<std::mutex> lock(mutex_);
        if (buf[i] != '\r') line += static_cast<char>(buf[i]);
        SlcanAdapterStep step;
        if (!adapter_.Push(buf[i], &step)) continue;
        commands_.push_back(line);
        line.clear();
        outgoing_.append(step.reply, step.reply_length);
        if (step.command == SlcanHostCommand::kTransmit && step.accepted) {
          transmitted_.push_back(FormatCandumpFrame(step.frame));
        }
      }
    }
  }

  PseudoTerminal* pty_;
  std::mutex mutex_;
  SlcanAdapter adapter_;
  std::string outgoing_;
  std::vector<std::string> commands_;
  std::vector<std::string> transmitted_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

CanFrame Frame(const char* candump) { return ParseCandumpFrame(candump).frame; }

// Receives until a frame arrives (or 2 s pass).
CanResult ReceiveFrame(CanBus* bus, CanFrame* frame) {
  return bus->Receive(frame, milliseconds(2000));
}

TEST(SlcanBusTest, OpensWithCloseBitrateOpenAndCarriesFramesBothWays) {
  PseudoTerminal pty = PseudoTerminal::Open();
  AdapterEmulation adapter(&pty);
  std::unique_ptr<CanBus> bus = OpenCanBus("slcan:" + pty.slave_path() + "@500000");
  EXPECT_EQ(bus->Describe(), "slcan:" + pty.slave_path() + "@500000");
  EXPECT_EQ(adapter.commands(), (std::vector<std::string>{"C", "S6", "O"}));
  EXPECT_TRUE(adapter.is_open());

  // Host to bus: an M5 FRAMP for module 3, a read, an extended and a remote frame.
  for (const char* f : {"0E3#0B040000803F", "0C2#0A3C", "1ABCDEF0#FF", "0C2#R2"}) {
    const CanResult r = bus->Send(Frame(f));
    EXPECT_TRUE(r.ok()) << r.message;
  }
  EXPECT_EQ(adapter.WaitTransmitted(4),
            (std::vector<std::string>{"0E3#0B040000803F", "0C2#0A3C", "1ABCDEF0#FF", "0C2#R2"}));

  // Bus to host: the module's replies; the adapter's "z\r" answers are skipped.
  adapter.DeliverFrame(Frame("0A3#0B0E000080BF1001"));
  adapter.DeliverFrame(Frame("0A2#0A3C0000003F"));
  CanFrame got;
  CanResult r = ReceiveFrame(bus.get(), &got);
  ASSERT_TRUE(r.ok()) << r.message;
  EXPECT_EQ(FormatCandumpFrame(got), "0A3#0B0E000080BF1001");
  r = ReceiveFrame(bus.get(), &got);
  ASSERT_TRUE(r.ok()) << r.message;
  EXPECT_EQ(FormatCandumpFrame(got), "0A2#0A3C0000003F");
  EXPECT_EQ(static_cast<SlcanBus*>(bus.get())->stats().transmitted, 4u);

  // Nothing more: a timeout, after about the time asked.
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_EQ(bus->Receive(&got, milliseconds(50)).status, CanStatus::kTimeout);
  EXPECT_GE(std::chrono::steady_clock::now() - t0, milliseconds(45));

  // Closing the bus closes the channel.
  bus.reset();
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(2);
  while (adapter.is_open() && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(milliseconds(1));
  }
  EXPECT_FALSE(adapter.is_open());
  EXPECT_EQ(adapter.commands().back(), "C");
}

TEST(SlcanBusTest, SurvivesSplitLinesGarbageAndReportsABel) {
  PseudoTerminal pty = PseudoTerminal::Open();
  AdapterEmulation adapter(&pty);
  SlcanOptions options;
  options.bitrate_bps = 1000000;
  SlcanBus bus(SerialPort::Open(pty.slave_path(), 115200), options);
  EXPECT_EQ(adapter.commands(), (std::vector<std::string>{"C", "S8", "O"}));

  adapter.Deliver("t0A3");  // a line split across writes, garbage, an overlong line
  std::this_thread::sleep_for(milliseconds(20));
  adapter.Deliver("100\r\xff\xfe junk\r" + std::string(300, 'A') + "\rt0A2100\r");
  CanFrame got;
  CanResult r = bus.Receive(&got, milliseconds(2000));
  ASSERT_TRUE(r.ok()) << r.message;
  EXPECT_EQ(FormatCandumpFrame(got), "0A3#00");
  r = bus.Receive(&got, milliseconds(2000));
  ASSERT_TRUE(r.ok()) << r.message;
  EXPECT_EQ(FormatCandumpFrame(got), "0A2#00");
  EXPECT_EQ(bus.stats().bad_lines, 2u);

  adapter.Deliver("\x07");
  r = bus.Receive(&got, milliseconds(2000));
  EXPECT_EQ(r.status, CanStatus::kError);
  EXPECT_NE(r.message.find("BEL"), std::string::npos) << r.message;
  // The bus goes on after a BEL.
  adapter.DeliverFrame(Frame("0A1#00"));
  r = bus.Receive(&got, milliseconds(2000));
  ASSERT_TRUE(r.ok()) << r.message;
  EXPECT_EQ(FormatCandumpFrame(got), "0A1#00");
}

TEST(SlcanBusTest, OpeningFailsClearlyWhenNothingAnswers) {
  PseudoTerminal pty = PseudoTerminal::Open();  // no adapter behind it
  SlcanOptions options;
  options.answer_timeout = milliseconds(100);
  try {
    SlcanBus bus(SerialPort::Open(pty.slave_path(), 115200), options);
    FAIL() << "expected CanBusError";
  } catch (const CanBusError& e) {
    EXPECT_NE(std::string(e.what()).find("no answer to C"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(pty.slave_path()), std::string::npos) << e.what();
  }
}

TEST(SlcanBusTest, SendingAnInvalidFrameIsAnErrorNotAWrite) {
  PseudoTerminal pty = PseudoTerminal::Open();
  AdapterEmulation adapter(&pty);
  SlcanBus bus(SerialPort::Open(pty.slave_path(), 115200), SlcanOptions());
  CanFrame bad;
  bad.id = 0x800;  // 12 bits in a standard frame
  EXPECT_EQ(bus.Send(bad).status, CanStatus::kError);
  bad.id = 1;
  bad.dlc = 9;
  EXPECT_EQ(bus.Send(bad).status, CanStatus::kError);
  std::this_thread::sleep_for(milliseconds(20));
  EXPECT_TRUE(adapter.transmitted().empty());
}

}  // namespace
}  // namespace vsgrasp
