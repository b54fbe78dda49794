#pragma once
// What each fuzz target does with one input, shared by the libFuzzer programs (fuzz_*.cpp,
// built with -DSHAKEARRAY_FUZZ=ON and clang) and by the test suite, which replays every
// file of fuzz/corpus/ and fuzz/regressions/ through them (tests/test_fuzz_replay.cpp).
// An input may be refused with the parsers' own errors (std::invalid_argument,
// std::runtime_error and their kin); anything else escaping, a crash, a hang or a
// sanitizer report is a bug.

#include <cstddef>
#include <cstdint>

namespace shakearray::fuzz {

/// The bytes as a ground-motion record, in every format and with and without a unit.
void record(const std::uint8_t* data, std::size_t size);

/// The bytes as a TOML configuration overlaid on the default, then every section read.
void config(const std::uint8_t* data, std::size_t size);

/// The bytes as a lab record (identify/lab_data.hpp), CSV and MTS text, with a time column
/// and without, then the excitation check on its first channel.
void lab_text(const std::uint8_t* data, std::size_t size);

/// The bytes as a lab's text export (MTS DAQ, 793, TestSuite and others: a header block,
/// date-times, events), timed by the default, a date-time, an index and the given rate.
void lab_export(const std::uint8_t* data, std::size_t size);

/// The bytes as a LabVIEW LVM file, timed by its X column, by Delta_X and by the given rate.
void lab_lvm(const std::uint8_t* data, std::size_t size);

/// An HDF5 file the bytes describe (datasets' paths, types, shapes, values, units and dt
/// attributes), written valid and then read by the .h5 reader (its logic, not libhdf5's).
void lab_h5(const std::uint8_t* data, std::size_t size);

/// The bytes as a CSV lab record (time, a drive in V, the table's acceleration, a delta p in
/// bar, a specimen's acceleration in g),
/// then the whole identify pipeline on it: the checks, every kind's fit in both domains
/// (five iterations each), the covariance and the comparisons.
void identify_pipeline(const std::uint8_t* data, std::size_t size);

/// The bytes as a drive file (iterate/drive_file.hpp) of 1 and of 2 tables.
void drive(const std::uint8_t* data, std::size_t size);

/// The bytes as a benchmark suite (experiments/suite/suite.hpp), expanded and every run checked
/// when it has at most 200 runs.
void suite(const std::uint8_t* data, std::size_t size);

/// The bytes as a .mat file (libmatio), plain variables and the dSPACE layout.
void lab_mat(const std::uint8_t* data, std::size_t size);

}  // namespace shakearray::fuzz
