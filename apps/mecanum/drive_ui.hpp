#pragma once
// What run and demo print while driving and after: the live status line and the summary.

#include <string>

#include "runtime/realtime_run.hpp"

namespace mecanum::cli {

/// A progress callback: a live line on a terminal, every 25 % otherwise.
ProgressFn status_line();

/// Prints the summary, writes the report into dir; returns the exit code.
int finish_run(const Scene& scene, const RunResult& r, const std::string& dir);

}  // namespace mecanum::cli
