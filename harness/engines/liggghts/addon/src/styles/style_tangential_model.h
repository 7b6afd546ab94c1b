// SPDX-License-Identifier: GPL-2.0-or-later (see COPYING in harness/engines/liggghts/addon)
// Replacement for the generated LIGGGHTS header (not shipped by Debian).
// history/attrition is deliberately NOT listed here (see attrition_model.h):
// listing it would change the library's run-time-dispatch ContactModel<GranStyle<>>.
#include "tangential_model_history.h"
