// SIGINT and SIGTERM: a clean stop. The first signal asks the run to stop; the loops that make
// frames check between frames (ThrowIfInterrupted) and throw Interruption, so every file under
// way is dropped with its temporary (AtomicFile) and nothing torn is left. The program then
// dies of the same signal (exit status 128 + n: 130 for SIGINT, 143 for SIGTERM), and the run
// resumes exactly where it stopped. A second signal kills at once.
#pragma once

#include <exception>

namespace sparksim {

class Interruption : public std::exception {
 public:
  explicit Interruption(int signal) : signal_(signal) {}
  int signal() const { return signal_; }
  const char* what() const noexcept override { return "interrupted"; }

 private:
  int signal_;
};

// Installs the handlers of SIGINT and SIGTERM (once, at the start of main).
void InstallInterruptHandlers();
// The signal that asked the run to stop, 0 when none did.
int InterruptSignal();
// Throws Interruption when a signal asked the run to stop.
void ThrowIfInterrupted();
// Restores the default action of `signal` and raises it: the process ends as if killed by it.
[[noreturn]] void DieOfSignal(int signal);

}  // namespace sparksim
