// Carrier frequencies of the GNSS signals by system and RINEX band digit
// (the second character of an observation code: "L1C" -> '1').
#pragma once

#include <optional>

namespace fixlag::gnss {

/// Hz; nullopt for a band the system does not transmit. GLONASS FDMA bands
/// (1, 2) need the satellite's frequency channel k (-7..6).
std::optional<double> carrierFrequency(char system, char band, int glonass_channel = 0);

}  // namespace fixlag::gnss
