#pragma once
// Settings in EEPROM: [version u16][settings][crc16 over version + settings].
// Invalid version or CRC -> factory defaults (the caller writes them back).
//
// Writing never waits: an EEPROM byte takes 3.4 ms, so save() only starts a
// write and poll(), called every main-loop pass, writes one byte whenever the
// EEPROM is idle (EEPE clear). A write interrupted by a reset leaves a record
// whose CRC fails, so the next start loads the defaults (and says so).
#include "settings.h"

namespace settings_store {

/// Loads the settings; returns false when the defaults had to be used.
bool load(mecanum_fw::Settings& s);
/// Starts writing `s` (which must stay valid until the write ends; a new
/// save() restarts it). Bytes that already hold their value are not rewritten.
void save(const mecanum_fw::Settings& s);
/// At most one EEPROM byte per call, and only when the EEPROM is idle.
void poll();

}  // namespace settings_store
