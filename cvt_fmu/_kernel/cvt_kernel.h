/*
 * The dynamics kernel's interface, declared once: the names and order of its inputs, outputs, state, settable
 * parameters and design scalars (X-macros). cvt_layout() exports them, and cvt_fmu/kernel.py checks them against
 * the Python schema (cvt_fmu/dynamics.py, cvt_fmu/tables.py) when it loads the library, so that a reordered or
 * renamed field cannot pass silently. The model itself (struct CvtModel) is private to dynamics.c: it is built
 * from a design container (tables and design scalars, cvtb.h) and the parameters.
 */
#ifndef CVT_KERNEL_H
#define CVT_KERNEL_H

#include <stddef.h>

/* inputs of a step */
#define CVT_INPUTS(X) X(input_torque_Nm) X(load_speed_rad_s) X(ratio_command) X(normal_force_command_N) \
    X(ambient_temperature_C)

/* outputs after a step */
#define CVT_OUTPUTS(X) \
    X(input_speed_rad_s) X(output_torque_Nm) X(output_speed_rad_s) X(roller_speed_rad_s) X(idler_speed_rad_s) \
    X(actual_ratio) X(ideal_ratio) X(tilt_angle_rad) X(efficiency) X(speed_efficiency) X(torque_efficiency) \
    X(loss_slip_W) X(loss_spin_W) X(loss_bearing_W) X(creep_input) X(creep_idler) X(creep_output) \
    X(max_pressure_Pa) X(traction_safety_factor) X(traction_reserve) X(contact_normal_force_N) X(clamping_force_N) \
    X(ratio_command_saturated) X(energy_input_J) X(energy_output_J) X(energy_slip_J) X(energy_spin_J) \
    X(energy_bearing_J) X(energy_shaft_damping_J) X(energy_kinetic_J) X(energy_elastic_J) \
    X(energy_balance_residual_J) X(input_power_W) X(output_power_W) X(gross_slip) X(normal_force_limited) \
    X(film_temperature_input_max_C) X(film_temperature_input_mean_C) X(film_temperature_output_max_C) \
    X(film_temperature_output_mean_C) X(film_temperature_idler_max_C) X(film_temperature_idler_mean_C) \
    X(rolling_elements_temperature_C) X(oil_temperature_C) X(housing_temperature_C) X(heat_to_ambient_W) \
    X(energy_heat_rejected_J) X(heat_stored_J) X(heat_balance_residual_J) X(bulk_temperature_clamped)

/* the integrated state */
#define CVT_STATES(X) \
    X(w_in) X(w_roller) X(w_idler) X(w_out) X(twist) X(tilt) X(e_in) X(e_out) X(e_slip) X(e_spin) X(e_bearing) \
    X(e_damping) X(e_stored0) X(temp_elements) X(temp_oil) X(temp_housing) X(e_rejected)

/* parameters a host may change without new tables (the CVT FMU parameters of the same names) */
#define CVT_PARAMETERS(X) \
    X(inertias_from_geometry) X(input_disc_inertia_kg_m2) X(roller_inertia_kg_m2) X(idler_inertia_kg_m2) \
    X(output_disc_inertia_kg_m2) X(lumped_input_inertia_kg_m2) X(shaft_stiffness_Nm_per_rad) \
    X(shaft_damping_Nms_per_rad) X(actuator_time_constant_s) X(actuator_rate_limit_rad_s) X(cam_preload_N) \
    X(cam_gain_N_per_Nm) X(min_film_thickness_m) X(max_internal_step_s) X(max_creep) \
    X(bearing_smoothing_speed_rad_s) X(oil_volume_L) X(steel_mass_kg) X(housing_heat_capacity_J_K) \
    X(element_oil_conductance_W_K) X(oil_housing_conductance_W_K) X(housing_ambient_conductance_W_K)

/* scalars of a design besides its contact tables (cvt_fmu/dynamics.py computes them from the variator and the
   clamping law; an FMU carries them in its variable container) */
#define CVT_DESIGN(X) \
    X(n_rollers) X(out_sign) X(roller_bearing_kind) X(rb_c0) X(rb_x) X(rb_b) X(rb_c1) X(ib_c0) X(ib_x) X(ib_b) \
    X(j_input_geometry) X(j_roller_geometry) X(j_idler_geometry) X(j_output_geometry) X(clamp_mode) \
    X(normal_force_N) X(normal_force_min_N) X(normal_force_max_N) X(clamp_safety_factor) X(fluid_temperature_C) \
    X(warm_up) X(oil_density_kg_m3) X(oil_specific_heat_J_kg_K) X(steel_specific_heat_J_kg_K)

/* block "tables.grid" of a tables container (cvt_fmu/tables.py): how to read its contact tables */
#define CVT_GRID(X) \
    X(ncontacts) X(log_rho_min) X(log_rho_step) X(log_rho_nodes) X(beta_nodes) X(beta_step) X(film_exponent) \
    X(thermal) X(speed_nodes) X(log_speed_min) X(log_speed_step) X(temperature_nodes) X(temperature_min_C) \
    X(temperature_step_C)

#define CVT_IN_ITEM(name) IN_##name,
#define CVT_OUT_ITEM(name) OUT_##name,
#define CVT_ST_ITEM(name) ST_##name,
#define CVT_PAR_ITEM(name) PAR_##name,
#define CVT_DES_ITEM(name) DES_##name,
#define CVT_GRID_ITEM(name) GRID_##name,
enum CvtInput { CVT_INPUTS(CVT_IN_ITEM) CVT_N_INPUT };
enum CvtOutput { CVT_OUTPUTS(CVT_OUT_ITEM) CVT_N_OUTPUT };
enum CvtState { CVT_STATES(CVT_ST_ITEM) CVT_N_STATE };
enum CvtParameter { CVT_PARAMETERS(CVT_PAR_ITEM) CVT_N_PARAMETER };
enum CvtDesign { CVT_DESIGN(CVT_DES_ITEM) CVT_N_DESIGN };
enum CvtGrid { CVT_GRID(CVT_GRID_ITEM) CVT_N_GRID };
#undef CVT_IN_ITEM
#undef CVT_OUT_ITEM
#undef CVT_ST_ITEM
#undef CVT_PAR_ITEM
#undef CVT_DES_ITEM
#undef CVT_GRID_ITEM

enum CvtLayoutKind {
    CVT_LAYOUT_INPUT, CVT_LAYOUT_OUTPUT, CVT_LAYOUT_STATE, CVT_LAYOUT_PARAMETER, CVT_LAYOUT_DESIGN, CVT_LAYOUT_GRID,
    CVT_LAYOUT_DEFERRED
};

typedef struct CvtModel CvtModel;

/* name of item i of a layout kind, NULL past the end */
const char *cvt_layout(int kind, int i);
/* 1 when `names` (n bytes, comma-separated, not terminated) are exactly the kind's names in order */
int cvt_layout_matches(int kind, const char *names, size_t n);
/* sizeof(CvtModel): the caller allocates the model */
size_t cvt_model_size(void);
/* build a model from a tables container (kept alive by the caller, who verifies its checksum once: the native FMU
   when it reads the file, cvt_fmu.container.read in Python; this checks its structure), the design scalars, the
   parameters and, for clamping mode 3, the capacity table (kept alive too; NULL and 0 otherwise): n_clamping
   doubles laid out as [n_tilts, n_forces, tilts [rad] (n_tilts), forces [N] (n_forces), forward and reverse
   capacity [N m] (n_tilts x n_forces each, tilt-major)] (cvt_fmu/clamping.py); 0 or an error code with a message */
int cvt_model_init(CvtModel *m, const void *tables, size_t size, const double *design, const double *parameters,
                   const double *clamping, size_t n_clamping, char *msg, int len);
/* consistent initial state: rolling without creep at the input speed and the ideal ratio (saturated to the range) */
void cvt_initial_state(const CvtModel *m, double *state, double input_speed, double ideal_ratio);
/* the outputs a step may leave to be computed when a host reads them: the traction safety factor's peak scan and
   the film temperatures, the cost of a third of a thermal step, which few hosts read at every step */
#define CVT_DEFERRED(X) \
    X(traction_safety_factor) X(traction_reserve) X(film_temperature_input_max_C) X(film_temperature_input_mean_C) \
    X(film_temperature_output_max_C) X(film_temperature_output_mean_C) X(film_temperature_idler_max_C) \
    X(film_temperature_idler_mean_C)

/* what cvt_deferred needs of the last step (cvt_step_size() bytes, allocated by the caller) */
typedef struct CvtStep CvtStep;
size_t cvt_step_size(void);
/* advance by dt (0: outputs only); 0, or an error code with a message and the state, the outputs and *last
   unchanged. last NULL: every output; else the deferred ones (CVT_DEFERRED) are left as they were (unless gross slip
   begins) until cvt_deferred computes them from *last */
int cvt_step(const CvtModel *m, double *state, const double *inputs, double dt, double *outputs, CvtStep *last,
             char *msg, int len);
/* the deferred outputs of the last step into outputs, if they are not computed yet: 1 when it computed them */
int cvt_deferred(const CvtModel *m, CvtStep *last, double *outputs);
/* a new *last, or one whose step is not wanted any more (the state was replaced): nothing deferred */
void cvt_step_reset(CvtStep *last);
/* interpolated traction of contact i (for tests): F, M, dF/dc, dF/ds, dM/dc, dM/ds, p_max, F_lim, the film's max
   and mean temperature rise [K] */
void cvt_contact_traction(const CvtModel *m, int i, double tilt, double fn, double u, double temp, double cv, double s,
                          double *out);
/* the warm-up's lumped network (rolling elements, oil, housing) over n intervals dt[k] from temps[0..2], the contacts'
   heat qe[k] [W] into the rolling elements and the bearings' qo[k] into the oil, the ambient at t_amb [degC]; par =
   the network's parameters (the last six of CVT_PARAMETERS, in their order), props = the oil's density and specific
   heat and the steel's (the last three of CVT_DESIGN). Writes the temperatures after each interval to temps[3 (k + 1)
   ..], the heat rejected in it [J] to rejected[k], and the capacities C_e, C_o, C_h [J/K] and conductances [W/K] to
   net_out[6]: the one law the dynamic model integrates (backward Euler) */
void cvt_warm_up(const double *par, const double *props, int n, const double *dt, const double *qe, const double *qo,
                 double t_amb, double *temps, double *rejected, double *net_out);
/* tilt angle of an ideal ratio on the design's geometry grid (saturated to the range) */
double cvt_tilt_for_ratio(const CvtModel *m, double ratio);
/* what a host should hear once, when it begins between the outputs `before` and `after` of a step (gross slip,
   the normal force limited to the tables): 1 and the message, else 0 */
int cvt_notice(const double *before, const double *after, const double *inputs, char *msg, int len);

#endif
