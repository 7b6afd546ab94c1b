// SPDX-License-Identifier: GPL-2.0-or-later (see COPYING in harness/engines/liggghts/addon)
// Replacement for the generated LIGGGHTS header (not shipped by Debian): no cohesion model used.
