#pragma once
/// \file
/// Printing bench_e2e's report: the lock-step section (the loop beside the bare echoes, where
/// the time goes) and the real-time sections without and with the tap, each with its checks.
#include <cstdint>

#include "bare_echo.hpp"
#include "e2e/evaluate.hpp"
#include "e2e/run.hpp"

namespace rwbc::bench::e2e {

/// \p untapped: the same lock-step run without the tap (the headline loop); \p run: with it.
void ReportLockstep(const LoopRun& untapped, const LoopRun& run, const EchoRun& before,
                    const EchoRun& after, const EchoRun& loaded, const EchoRun& plant_only,
                    const EchoLoad& load, std::uint64_t steps, Checks& checks);

/// The real-time run without the tap (each writer has one reader): the plant's own count and
/// the service's report.
void ReportRealtimeUntapped(const LoopRun& run, double seconds, Checks& checks);

/// The real-time run with the tap: every plant step of the window judged in time, late or
/// missed, beside the service's and the plant's own figures.
void ReportRealtime(const LoopRun& run, double seconds, Checks& checks);

}  // namespace rwbc::bench::e2e
