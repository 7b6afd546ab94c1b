/* attrition-kit LIGGGHTS add-on: tangential model "history/attrition".

   Copyright (C) the attrition-kit authors.
   This program is free software; you can redistribute it and/or modify it
   under the terms of the GNU General Public License as published by the Free
   Software Foundation; either version 2 of the License, or (at your option)
   any later version. See harness/liggghts_addon/COPYING.

   Mechanics: TangentialModel<TANGENTIAL_HISTORY> of LIGGGHTS 3.8, unchanged
   (this class derives from it and calls it first). Wear on top, following
   docs/model.md R1-R3, R8, R9:
   - erosion alpha_e u^2 rho_p d_p once per contact, at its first step in
     contact (u = |vn|), each particle with its own density and diameter;
   - abrasion alpha_a |Fn| |vtr| dt every step in contact;
   - nothing in the set-up evaluation (shearupdate == 0);
   - useVelocityLimit (erode only if u > u_0, R4) and useForceLimit (no abrasion
     while |Fn| < Fn_min, R5);
   - outputAttritionSeparate: per-atom attrition_erosive and attrition_abrasive.
   Missing: attrition limit / clamp, coating, species, mass and size change,
   heating outputs, settings validation (R17); see README.md. */

#ifndef ATTRITION_KIT_TANGENTIAL_MODEL_HISTORY_ATTRITION_H
#define ATTRITION_KIT_TANGENTIAL_MODEL_HISTORY_ATTRITION_H

#include "contact_models.h"
#include "tangential_model_history.h"
#include "global_properties.h"
#include "fix_property_atom.h"
#include "modify.h"
#include "update.h"
#include "atom.h"
#include "error.h"
#include <cmath>

namespace LIGGGHTS {
namespace ContactModels {

// Unused by LIGGGHTS 3.8 (ids in use: no_history 1, history 2, tan_luding 4).
static const int TANGENTIAL_HISTORY_ATTRITION = 40;

namespace AttritionDetail {
// one per executable: the step at which attritionFlux was last zeroed
inline bigint & flux_reset_step() { static bigint s = -1; return s; }

inline MatrixProperty * createAbrasive(PropertyRegistry & r, const char * caller, bool sc)
{ return MODEL_PARAMS::createPerTypePairProperty(r, "abrasiveWearSeverity", caller, sc, 0.0, BIG); }
inline MatrixProperty * createErosive(PropertyRegistry & r, const char * caller, bool sc)
{ return MODEL_PARAMS::createPerTypePairProperty(r, "erosiveWearSeverity", caller, sc, 0.0, BIG); }
inline MatrixProperty * createVelocityLimit(PropertyRegistry & r, const char * caller, bool sc)
{ return MODEL_PARAMS::createPerTypePairProperty(r, "velocityLimit", caller, sc, 0.0, BIG); }
inline MatrixProperty * createForceLimit(PropertyRegistry & r, const char * caller, bool sc)
{ return MODEL_PARAMS::createPerTypePairProperty(r, "forceLimit", caller, sc, 0.0, BIG); }
}

template<>
class TangentialModel<TANGENTIAL_HISTORY_ATTRITION> : public TangentialModel<TANGENTIAL_HISTORY>
{
  typedef TangentialModel<TANGENTIAL_HISTORY> Base;

  double ** abrasiveSeverity;
  double ** erosiveSeverity;
  double ** velocityLimit;
  double ** forceLimit;
  bool useVelocityLimit;
  bool useForceLimit;
  bool outputSeparate;
  int touch_offset;          // history: (last step in contact) + 1, 0 = never
  FixPropertyAtom * fix_attrition;
  FixPropertyAtom * fix_flux;
  FixPropertyAtom * fix_erosive;    // outputAttritionSeparate only
  FixPropertyAtom * fix_abrasive;

  FixPropertyAtom * per_atom_output(const char * name)
  {
    FixPropertyAtom * fix = static_cast<FixPropertyAtom*>(
        modify->find_fix_property(name, "property/atom", "scalar", 0, 0, "tangential_model history/attrition", false));
    if (fix) return fix;
    char * fixarg[9];
    fixarg[0] = (char*)name;             // fix ID: dump custom ... f_NAME
    fixarg[1] = (char*)"all";
    fixarg[2] = (char*)"property/atom";
    fixarg[3] = (char*)name;             // variable name
    fixarg[4] = (char*)"scalar";
    fixarg[5] = (char*)"yes";            // restart
    fixarg[6] = (char*)"yes";            // communicate ghost
    fixarg[7] = (char*)"no";             // reverse communication
    fixarg[8] = (char*)"0.0";
    return modify->add_fix_property_atom(9, static_cast<char**>(fixarg), "tangential_model history/attrition");
  }

  inline void reset_flux()
  {
    bigint & last = AttritionDetail::flux_reset_step();
    if (last == update->ntimestep) return;
    last = update->ntimestep;
    double * const flux = fix_flux->vector_atom;
    const int n = atom->nlocal;
    for (int k = 0; k < n; k++) flux[k] = 0.0;
  }

  inline void add_wear(const int k, const double xi_e, const double xi_a)
  {
    const double dxi = xi_e + xi_a;
    fix_attrition->vector_atom[k] += dxi;
    fix_flux->vector_atom[k] += dxi / update->dt;
    if (outputSeparate) {
      fix_erosive->vector_atom[k] += xi_e;
      fix_abrasive->vector_atom[k] += xi_a;
    }
  }

public:
  TangentialModel(LAMMPS * lmp, IContactHistorySetup * hsetup, class ContactModelBase * c) :
    Base(lmp, hsetup, c),
    abrasiveSeverity(NULL), erosiveSeverity(NULL), velocityLimit(NULL), forceLimit(NULL),
    useVelocityLimit(false), useForceLimit(false), outputSeparate(false), touch_offset(-1),
    fix_attrition(NULL), fix_flux(NULL), fix_erosive(NULL), fix_abrasive(NULL)
  {
    touch_offset = hsetup->add_history_value("attrition_last_touch", "0");
  }

  inline void registerSettings(Settings & settings)
  {
    Base::registerSettings(settings);
    settings.registerOnOff("useVelocityLimit", useVelocityLimit, false);
    settings.registerOnOff("useForceLimit", useForceLimit, false);
    settings.registerOnOff("outputAttritionSeparate", outputSeparate, false);
  }

  inline void postSettings(IContactHistorySetup * hsetup, ContactModelBase * cmb)
  {
    Base::postSettings(hsetup, cmb);
    fix_attrition = per_atom_output("attrition");
    fix_flux = per_atom_output("attritionFlux");
    if (outputSeparate) {
      fix_erosive = per_atom_output("attrition_erosive");
      fix_abrasive = per_atom_output("attrition_abrasive");
    }
  }

  inline void connectToProperties(PropertyRegistry & registry)
  {
    Base::connectToProperties(registry);
    const char * caller = "tangential_model history/attrition";
    registry.registerProperty("abrasiveWearSeverity", &AttritionDetail::createAbrasive);
    registry.registerProperty("erosiveWearSeverity", &AttritionDetail::createErosive);
    registry.connect("abrasiveWearSeverity", abrasiveSeverity, caller);
    registry.connect("erosiveWearSeverity", erosiveSeverity, caller);
    if (useVelocityLimit) {
      registry.registerProperty("velocityLimit", &AttritionDetail::createVelocityLimit);
      registry.connect("velocityLimit", velocityLimit, caller);
    }
    if (useForceLimit) {
      registry.registerProperty("forceLimit", &AttritionDetail::createForceLimit);
      registry.connect("forceLimit", forceLimit, caller);
    }
  }

  inline void beginPass(SurfacesIntersectData & sidata, ForceData & fi, ForceData & fj)
  {
    Base::beginPass(sidata, fi, fj);
    if (sidata.computeflag && sidata.shearupdate) reset_flux();
  }

  inline void surfacesIntersect(SurfacesIntersectData & sidata, ForceData & i_forces, ForceData & j_forces)
  {
    Base::surfacesIntersect(sidata, i_forces, j_forces);   // mechanics, unchanged

    if (!(sidata.computeflag && sidata.shearupdate)) return;   // R9: no wear in set-up
    reset_flux();   // wall passes have no beginPass

    double * const touch = &sidata.contact_history[touch_offset];
    const double now = static_cast<double>(update->ntimestep);
    const bool new_contact = (*touch != now);   // stored value is (previous step) + 1
    *touch = now + 1.0;

    const int i = sidata.i;
    const int j = sidata.j;
    const int itype = sidata.itype;
    const int jtype = sidata.jtype;
    const double * const density = atom->density;
    const double * const radius = atom->radius;
    const int nlocal = atom->nlocal;
    // newton off: a pair with a ghost is computed on both ranks, each updates its own atom
    const bool do_j = !sidata.is_wall && j < nlocal;

    // R3: abrasion every step, Archard, same fraction for both particles
    double xi_a = 0.0;
    const double absFn = fabs(sidata.Fn);
    if (!useForceLimit || absFn >= forceLimit[itype][jtype]) {
      const double vtr = sqrt(sidata.vtr1*sidata.vtr1 + sidata.vtr2*sidata.vtr2 + sidata.vtr3*sidata.vtr3);
      xi_a = abrasiveSeverity[itype][jtype] * absFn * vtr * update->dt;
    }

    // R1, R2: erosion once per contact, each particle with its own rho_p and d_p
    double xi_ei = 0.0, xi_ej = 0.0;
    if (new_contact) {
      const double u = fabs(sidata.vn);
      if (!useVelocityLimit || u > velocityLimit[itype][jtype]) {
        const double a_e = erosiveSeverity[itype][jtype];
        xi_ei = a_e * u * u * density[i] * 2.0 * radius[i];
        if (do_j) xi_ej = a_e * u * u * density[j] * 2.0 * radius[j];
      }
    }

    // no cap here (spike): see README "clamp"
    if (i < nlocal) add_wear(i, xi_ei, xi_a);
    if (do_j) add_wear(j, xi_ej, xi_a);
  }

  // Base::surfacesClose zeroes the shear; the touch stamp is left stale on purpose:
  // a later touch is a new contact because the stamp is not (that step - 1) + 1.
};

}
}

#endif
