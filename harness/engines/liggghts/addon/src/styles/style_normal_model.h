// SPDX-License-Identifier: GPL-2.0-or-later (see COPYING in harness/engines/liggghts/addon)
// Replacement for the generated LIGGGHTS header (not shipped by Debian):
// only the normal models the add-on registers. hooke relies on includes that
// hertz pulls in, so hertz comes first.
#include "normal_model_hertz.h"
#ifndef NORMAL_MODEL
#include "neighbor.h"
#include "math_extra_liggghts.h"
#endif
#include "normal_model_hooke.h"
