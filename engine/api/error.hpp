// The one error hierarchy of oddsweep. Every failure the engine reports is one of these, so
// the command line maps each kind to its documented exit code in one place (cli.cpp).
#pragma once

#include <stdexcept>
#include <string>

namespace oddsweep {

/// Base of every oddsweep error.
class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// The study file (or a command-line argument) is invalid. Raised before any work starts.
/// The message already carries "file:line:column: key.path: what is wrong".
class StudyError : public Error {
 public:
  using Error::Error;
};

/// A model was asked for something it does not have, or got parameters out of bounds.
class ModelError : public Error {
 public:
  using Error::Error;
};

/// Reading or writing a results file (or a journal) failed.
class StoreError : public Error {
 public:
  using Error::Error;
};

/// The files a command works on are not in a state it can proceed from: a live run writes
/// the output, an interrupted run's journal waits there for --resume, or shards are missing.
/// Raised before any work: nothing was run or written.
class StateError : public Error {
 public:
  using Error::Error;
};

/// An integration could not be set up or carried on (the scheduler turns it into a job status;
/// outside a sweep, for example in a threshold search, it propagates).
class IntegrationError : public Error {
 public:
  using Error::Error;
};

/// A threshold or calibration search failed (no sign change in the bracket, NLopt failure).
class SearchError : public Error {
 public:
  using Error::Error;
};

/// A stop request (SIGTERM, SIGINT; engine/core/stop.hpp) ended the work before it was done:
/// nothing half-done is kept, what was finished is (a run's journal).
class Interrupted : public Error {
 public:
  using Error::Error;
};

/// The shortest text that reads back as `value` (std::to_chars): numbers in error messages.
std::string format_number(double value);

}  // namespace oddsweep
