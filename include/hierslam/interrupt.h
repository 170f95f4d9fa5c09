#pragma once
// Stopping long work early (Ctrl-C): a process-wide request that the tracking and mapping
// iterations poll. A signal handler may call request_interrupt() (it only stores to a lock-free
// atomic); the SLAM loop then throws Interrupted from inside the current iteration, and
// SlamSystem::process() undoes the unfinished frame so that the state is that of the last
// completed frame (what a checkpoint then holds).
#include <hierslam/error.h>

namespace hierslam {

/// Thrown by throw_if_interrupted() once an interrupt was requested.
class Interrupted : public Error {
 public:
  Interrupted() : Error("interrupted") {}
};

/// Asks every running computation to stop at its next check. Async-signal-safe.
void request_interrupt() noexcept;
/// Whether an interrupt was requested and not cleared since.
bool interrupt_requested() noexcept;
/// Forgets a request (a program that goes on after handling one).
void clear_interrupt() noexcept;
/// Throws Interrupted when an interrupt was requested; the iteration loops call it.
void throw_if_interrupted();

}  // namespace hierslam
