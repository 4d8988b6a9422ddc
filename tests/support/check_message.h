// Assertions on the message of a rejected option: it must name the field
// and, where it reports the rejected value, report it as "got <value>".
//
//   options.max_iterations = 0;
//   EXPECT_TRUE(CheckRejects(options, "max_iterations", 0));
#pragma once

#include <string>

#include <gtest/gtest.h>

namespace dpba {
namespace test_support {

// Whether `message` names `field` as a whole identifier (a dotted prefix
// such as "evaluation." may precede it).
::testing::AssertionResult NamesField(const std::string& message,
                                      const std::string& field);

// NamesField, and after the field's name the message reports `value` as
// "got <number>" (to the 6 decimals of std::to_string; nan matches nan).
::testing::AssertionResult NamesFieldAndValue(const std::string& message,
                                              const std::string& field,
                                              double value);

// Whether options.Check() rejects `options` with a message that names
// `field` (and reports `value`). Each call starts from an empty message.
template <class Options>
::testing::AssertionResult CheckRejects(const Options& options,
                                        const std::string& field) {
  std::string why;
  if (options.Check(&why)) {
    return ::testing::AssertionFailure()
           << "Check() accepts the options; expected a rejection naming "
           << field;
  }
  return NamesField(why, field);
}

template <class Options>
::testing::AssertionResult CheckRejects(const Options& options,
                                        const std::string& field,
                                        double value) {
  std::string why;
  if (options.Check(&why)) {
    return ::testing::AssertionFailure()
           << "Check() accepts the options; expected a rejection naming "
           << field << " = " << value;
  }
  return NamesFieldAndValue(why, field, value);
}

}  // namespace test_support
}  // namespace dpba
