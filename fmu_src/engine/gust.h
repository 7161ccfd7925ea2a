/* The discrete 1-cosine gust, evaluated at every aerodynamic station.
 *
 * fb_gust is flexbeam.simulate.DiscreteGust: a stationary field in the inertial frame,
 *   w(X) = A/2 (1 - cos(2 pi s / L_g)) d   for 0 <= s <= L_g, else 0,   s = X_x - front,
 * with d the unit gust direction (inertial, file frame x forward, y left, z up at the start).  The
 * aircraft flies into it along +x, so each station meets the front when it gets there (the wing
 * before the tail).  fb_gust_uniform is flexbeam.simulate.one_minus_cosine_gust: the same
 * profile as a function of time only, uniform over the aircraft.
 *
 * fb_stations holds the aerodynamic stations ("gust.*" arrays of
 * flexbeam.engine.output_data.gust_arrays; strips, then fuselage elements, then rigid surfaces,
 * the order of the per-station wind inputs) and their positions relative to the reference node in
 * the body (file) frame.  As flexbeam.simulate does, the positions are set once, from the start
 * state's deformed shape (fb_stations_set_from_state, through fb_shape_recover), and each step
 * the station winds are evaluated at X = position + R(q) C_ref^T r_station and written to the
 * per-station slice of u.  C99, libc and libm only.
 */
#ifndef FB_GUST_H
#define FB_GUST_H

#include "fb_data.h"
#include "outputs.h"

typedef struct fb_gust {
    double amplitude;  /* A, m/s */
    double length;     /* L_g, m */
    double front;      /* inertial x of the gust front, m (DiscreteGust) */
    double airspeed;   /* m/s (uniform gust only) */
    double start;      /* s (uniform gust only) */
    double dir[3];     /* unit direction, inertial */
} fb_gust;

/* A DiscreteGust(amplitude, length, front, direction); 0 or FB_ERR_INPUT (length <= 0,
 * zero direction, non-finite values) with a message. */
FB_NODISCARD int fb_gust_discrete(fb_gust *g, double amplitude, double length, double front, const double *direction,
                     char *msg);
/* The same field placed by time, for hosts that give a start time instead of a front (the FMU,
 * fb_engine_set_gust): the reference node, at x_now (inertial x, m) at time t_now (s) and
 * flying at `airspeed` (m/s) along +x, meets the front at start_s; i.e.
 * front = x_now + airspeed (start_s - t_now), fixed from then on (DiscreteGust with that front). */
FB_NODISCARD int fb_gust_discrete_timed(fb_gust *g, double amplitude, double length, double airspeed, double start_s,
                           double t_now, double x_now, const double *direction, char *msg);
/* The wind (3, m/s) of a discrete gust at the inertial position X (3, m). */
void fb_gust_eval(const fb_gust *g, const double *X, double *w);

/* A one_minus_cosine_gust(amplitude, length, airspeed, start, direction); FB_ERR_INPUT if the
 * length or airspeed is not positive. */
FB_NODISCARD int fb_gust_uniform(fb_gust *g, double amplitude, double length, double airspeed, double start,
                    const double *direction, char *msg);
/* The uniform wind (3, m/s) of such a gust at time t (s). */
void fb_gust_uniform_eval(const fb_gust *g, double t, double *w);

typedef struct fb_stations {
    int n;             /* stations */
    int n_strip, n_fus, n_rigid;
    int u_offset;      /* first index of the per-station winds in u */
    int root;
    double C_ref[9];
    int *elems;        /* n_strip + n_fus element indices */
    int *rigid_nodes;  /* n_rigid */
    double *r_ac;      /* n_rigid x 3, node frame */
    double *pos;       /* n x 3: positions relative to the reference node, body (file) frame */
    int set;           /* positions set */
    double *shape_pos, *shape_frame; /* scratch for the shape recovery (N x 3, N x 9) */
    void *block;
    /* (added with the Kuessner gust model: optional "gust.leading_edge", "gust.strip_r_le") */
    int leading_edge;  /* 1: strips sit at their leading edge (flexbeam.simulate._station_positions) */
    double *r_le;      /* n_strip x 3: strip host point -> leading edge, element mid frame (in block) */
} fb_stations;

/* Read the "gust.*" arrays (the mesh size from o, an initialised fb_outputs of the same data). */
FB_NODISCARD int fb_stations_init(fb_stations *s, const fb_data *d, const fb_outputs *o, char *msg);
void fb_stations_free(fb_stations *s);
/* Station positions from the deformed shape of state x (flexbeam.simulate._station_positions). */
FB_NODISCARD int fb_stations_set_from_state(fb_stations *s, const fb_outputs *o, const double *x);
/* Station positions given directly (n x 3, relative to the reference node, file frame). */
void fb_stations_set_positions(fb_stations *s, const double *pos);
/* The station positions in use (n x 3). */
const double *fb_stations_positions(const fb_stations *s);
/* Write the gust wind of every station, at reference-node position (3) and quaternion (4), into
 * u[u_offset .. u_offset + 3 n) (replacing it, as simulate's with_gust).  FB_ERR_STATE if the
 * positions were never set, FB_ERR_INPUT for a NULL argument. */
FB_NODISCARD int fb_stations_wind(const fb_stations *s, const fb_gust *g, const double *position, const double *quaternion,
                     double *u);

/* sizeof(fb_stations) and sizeof(fb_gust), for bindings that allocate them opaquely. */
size_t fb_stations_sizeof(void);
size_t fb_gust_sizeof(void);

#endif
