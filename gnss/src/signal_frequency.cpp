#include "fixlag/gnss/signal_frequency.hpp"

namespace fixlag::gnss {

std::optional<double> carrierFrequency(char system, char band, int glonass_channel) {
  switch (system) {
    case 'G':
    case 'J':
      if (band == '1') return 1575.42e6;
      if (band == '2') return 1227.60e6;
      if (band == '5') return 1176.45e6;
      if (band == '6' && system == 'J') return 1278.75e6;
      return std::nullopt;
    case 'R':
      if (band == '1') return 1602.0e6 + 0.5625e6 * glonass_channel;
      if (band == '2') return 1246.0e6 + 0.4375e6 * glonass_channel;
      if (band == '3') return 1202.025e6;
      return std::nullopt;
    case 'E':
      if (band == '1') return 1575.42e6;
      if (band == '5') return 1176.45e6;
      if (band == '7') return 1207.14e6;
      if (band == '8') return 1191.795e6;
      if (band == '6') return 1278.75e6;
      return std::nullopt;
    case 'C':
      if (band == '2') return 1561.098e6;  // B1I (RINEX 3.02 also writes it "1")
      if (band == '1') return 1575.42e6;
      if (band == '7') return 1207.14e6;
      if (band == '6') return 1268.52e6;
      if (band == '5') return 1176.45e6;
      return std::nullopt;
    default:
      return std::nullopt;
  }
}

}  // namespace fixlag::gnss
