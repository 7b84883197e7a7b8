// The algorithms' options as settings (core/settings.hpp): every tunable field of the offline
// method and of the live aligner under one name, with its unit and meaning. Defaults are the
// option structs' own; validation is their check(). A new option is one field in its struct and
// one line here.
#pragma once

#include <string>

#include "align/online/online_aligner.hpp"
#include "align/pipeline/offline_aligner.hpp"
#include "core/settings.hpp"

namespace mvalign {

// [offline] and its sub-tables ([offline.clean], [offline.temporal], [offline.mcmc],
// [offline.camera_starts], [offline.ctw], [offline.frame_offset]): the offline method, which the
// live aligner also runs for its acquisitions. `prefix` is "offline".
void bind_offline_options(SettingsTable* table, const std::string& prefix, OfflineAlignOptions* options);

// [alignment], [alignment.lock], [sync] and, for its acquisitions, [offline]. The camera's
// intrinsics and video rate come from the caller (a calibration file, the stream).
void bind_online_options(SettingsTable* table, OnlineAlignOptions* options);

}  // namespace mvalign
