// Numbers in messages, written as Python's repr writes them: the fewest significant digits
// that read back as the same value (0.005, 0.2, 20, 1e-05, 3.4028235e+38, inf, nan), so an
// error shows the value the caller gave and the range as the table states it, without the
// noise of a fixed 17-digit precision ("0.0050000000000000001") or of std::to_string
// ("340282346638528859811704183484516925440.000000").
#pragma once

#include <string>

namespace shoal {

/// The shortest decimal that reads back as `value`; a whole number without ".0".
std::string number_text(double value);
/// The same for a float: the shortest decimal that reads back as the same float (0.1f is
/// "0.1", not the double 0.10000000149011612).
std::string number_text(float value);
/// A derived figure to three significant digits, written as number_text writes it: 0.805, not
/// 0.8049999999999999.
std::string three_digits(double value);

}  // namespace shoal
