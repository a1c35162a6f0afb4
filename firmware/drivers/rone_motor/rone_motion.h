/*
 * rone_motion.h - the r-one's wheels as arithmetic: the drive law of its
 * H-bridges, encoder counts unwrapped, odometry and the velocity
 * controller.  Pure functions over caller-owned structs, no registers, no
 * floats: the register layer (rone_motor.h) feeds them encoder counts every
 * controller period and writes the pulse widths they return.
 *
 * Units.  Speeds in mm/s, rotation rates in mrad/s, duties in 1/1000 of
 * full drive (per mille, -1000..1000, positive = forward), PWM widths in
 * counts of the 50 MHz PWM clock out of a period of TP_RONE_PWM_PERIOD.
 * One encoder count is 62.5 um of wheel travel (x4 decoding); the wheels
 * are TP_RONE_BASE_MM apart.  Left is wheel 0, right wheel 1.
 *
 * The drive law (per H-bridge, two inputs and no direction pin): duty
 * d > 0 holds the "reverse" line high for 99 % of the period and the
 * "forward" line for (100 - d/10) % of it, so the bridge alternates
 * between driving (only the reverse line high) and braking (both high);
 * d < 0 is the mirror image; d = 0 puts both lines low (coast); a brake is
 * both lines at 99 %.  Every "100 %" is clamped to 99 % of the period, as
 * the r-one's own firmware does (a full period would put the compare at
 * the counter's turning point, where this PWM is ill-defined: rone_motor.h).
 *
 * The controller, every TP_RONE_PERIOD_MS: the measured speed is the
 * period's count difference (62.5 um / 16 ms = 3.9 mm/s per count); the
 * set point moves towards the goal by at most TP_RONE_RAMP mm/s per period
 * (1 m/s^2); duty = feed-forward + (KP e - KD dv + I) / TP_RONE_PID_DIV,
 * I += KI e, where e = set point - speed and dv the change of the measured
 * speed; clamped to +-1000.  A set point of 0 gives duty 0 (coast) and
 * clears I.  The integral stops growing while the output is clamped in
 * the direction of the error, and is itself held within
 * +-TP_RONE_INTEG_MAX.  Gains: TP_RONE_KP etc. below (the r-one's, scaled
 * from percent to per mille; the derivative acts on the measured speed
 * and damps, where the r-one's subtracted the change of the error).
 */
#ifndef TRIPATROL_RONE_MOTION_H
#define TRIPATROL_RONE_MOTION_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* ---- the robot ----------------------------------------------------------- */
#define TP_RONE_LEFT 0
#define TP_RONE_RIGHT 1
#define TP_RONE_PERIOD_MS 16u /* controller and odometry period */
#define TP_RONE_BASE_MM 78    /* wheel base */
/* 62.5 um per count, as a fraction: counts * 125 / 2 = um */
#define TP_RONE_UM_PER_COUNT_NUM 125
#define TP_RONE_UM_PER_COUNT_DEN 2

/* ---- the PWM ------------------------------------------------------------- */
#define TP_RONE_PWM_PERIOD 2272u                                /* 50 MHz / 2272 = 22.0 kHz */
#define TP_RONE_PWM_WIDTH_MAX (TP_RONE_PWM_PERIOD * 99u / 100u) /* 2249: "100 %" */
#define TP_RONE_DUTY_FULL 1000

/* ---- the controller ------------------------------------------------------ */
#define TP_RONE_WHEEL_MAX 300 /* mm/s, each wheel's goal */
#define TP_RONE_RAMP 16       /* mm/s per period */
#define TP_RONE_FF_OFFSET 360 /* per mille, the motors' dead band */
#define TP_RONE_FF_GAIN 220   /* per mille per 100 mm/s */
#define TP_RONE_KP 80
#define TP_RONE_KI 40
#define TP_RONE_KD 15
#define TP_RONE_PID_DIV 10
#define TP_RONE_INTEG_MAX (TP_RONE_PID_DIV * TP_RONE_DUTY_FULL)
/* A command holds for this many periods (120 x 16 ms = 1.92 s, the
 * r-one's 20 x 96 ms); then both wheels coast. */
#define TP_RONE_TIMEOUT_PERIODS 120u

/* ---- the drive law ------------------------------------------------------- */
/* The widths of one wheel's two lines, in PWM counts (0..TP_RONE_PWM_WIDTH_MAX). */
typedef struct tp_rone_lines {
    uint16_t fwd; /* the "forward" line: PWM0 (left), PWM2 (right) */
    uint16_t rev; /* the "reverse" line: PWM1 (left), PWM3 (right) */
} tp_rone_lines;

/* duty per mille (clamped to +-1000) -> the two widths. */
void tp_rone_drive_law(int32_t duty, tp_rone_lines *out);
/* Both lines at "100 %": the bridge shorts the motor. */
void tp_rone_drive_brake(tp_rone_lines *out);

/* ---- encoders ------------------------------------------------------------ */
/* The counts moved between two readings of a 16-bit position counter
 * (maximum position 0xFFFF): -32768..32767. */
int32_t tp_rone_enc_delta(uint16_t now, uint16_t before);
/* The speed in mm/s for `counts` in one period, rounded to the nearest. */
int32_t tp_rone_speed_mms(int32_t counts);

/* ---- odometry ------------------------------------------------------------
 * Dead reckoning from the two wheels' counts, once a period: d = (dL + dR)/2,
 * dtheta = (dR - dL) / base, the position advanced by d along the heading
 * at the middle of the step.  x, y in 2^-17 um (so a step's rounding never
 * accumulates), the heading in urad in [0, 2 pi) with the remainder of
 * its division kept, the distance travelled in whole mm plus quarter um.
 * Heading 0 is the x axis, counter-clockwise positive. */
typedef struct tp_rone_odom {
    int64_t x, y;
    int32_t theta;     /* urad, 0 .. TP_RONE_2PI_URAD - 1 */
    int32_t theta_rem; /* 39ths of a urad, -38..38 */
    uint32_t odo_mm;
    uint32_t odo_rem; /* quarter um, < 4000 */
} tp_rone_odom;

#define TP_RONE_2PI_URAD 6283185
#define TP_RONE_PI_URAD 3141593

/* What a navigation layer reads: mm, mrad in (-3142, 3142], mm. */
typedef struct tp_rone_pose {
    int32_t x_mm, y_mm;
    int32_t theta_mrad;
    uint32_t odometer_mm;
} tp_rone_pose;

void tp_rone_odom_init(tp_rone_odom *o);
/* One period's counts of each wheel (|dl|, |dr| <= 32768, as
 * tp_rone_enc_delta gives them). */
void tp_rone_odom_step(tp_rone_odom *o, int32_t dl, int32_t dr);
void tp_rone_odom_pose(const tp_rone_odom *o, tp_rone_pose *p);
/* The heading alone, as tp_rone_odom_pose gives it (mrad). */
int32_t tp_rone_odom_theta_mrad(const tp_rone_odom *o);

/* Binary angles (65536 a turn): sine and cosine in Q15 (32768 = 1), from
 * a 65-entry quarter-wave table, linearly interpolated (error < 1e-4). */
int32_t tp_rone_sin_q15(uint16_t bam);
int32_t tp_rone_cos_q15(uint16_t bam);
/* An angle in urad (0 .. 4 pi) as a binary angle, rounded. */
uint16_t tp_rone_bam(uint32_t urad);

/* ---- the velocity controller --------------------------------------------- */
typedef struct tp_rone_wheel {
    int32_t integ; /* the integral term, in units of KI * mm/s */
    int16_t goal;  /* mm/s, limited to +-TP_RONE_WHEEL_MAX */
    int16_t set;   /* the ramped set point */
    int16_t speed; /* the last measured speed */
    int16_t duty;  /* the last output, per mille */
} tp_rone_wheel;

/* One period of one wheel: its counts in, its duty out. */
int32_t tp_rone_wheel_step(tp_rone_wheel *w, int32_t counts);

/* A translational and rotational command (tv mm/s, rv mrad/s, counter-
 * clockwise positive) as two wheel speeds: left = tv - rv * 39 / 1000,
 * right = tv + rv * 39 / 1000 (half the base in metres), each rounded and
 * then limited to +-TP_RONE_WHEEL_MAX on its own (a command beyond the
 * limit turns less than asked). */
void tp_rone_mix(int32_t tv, int32_t rv, int32_t *left, int32_t *right);

/* ---- both wheels, one period ---------------------------------------------- */
#define TP_RONE_MODE_VELOCITY 0 /* the controllers follow the goals */
#define TP_RONE_MODE_BRAKE 1    /* both bridges short their motors */
#define TP_RONE_MODE_DUTY 2     /* the duties as given, no controller (calibration) */

typedef struct tp_rone_motion {
    tp_rone_odom odom;
    tp_rone_wheel wheel[2];
    uint16_t timeout;  /* periods the command still holds; 0: none */
    uint16_t timeouts; /* commands that ran out while something moved */
    uint8_t mode;      /* TP_RONE_MODE_* */
} tp_rone_motion;

void tp_rone_motion_init(tp_rone_motion *m);
/* New goals for both wheels (limited to +-TP_RONE_WHEEL_MAX), under the
 * controller; holds for TP_RONE_TIMEOUT_PERIODS. */
void tp_rone_motion_goal(tp_rone_motion *m, int32_t left, int32_t right);
/* Brake both wheels until the next command (or the time-out: coast). */
void tp_rone_motion_brake(tp_rone_motion *m);
/* Fixed duties (per mille, clamped to +-1000), no controller, until the
 * next command (or the time-out). */
void tp_rone_motion_duty(tp_rone_motion *m, int32_t left, int32_t right);
/* Coast now: goals and set points 0, integrals cleared, velocity mode. */
void tp_rone_motion_halt(tp_rone_motion *m);
/* One period: the wheels' counts in (odometry, the time-out, then the
 * controllers), the four widths out (out[TP_RONE_LEFT], out[TP_RONE_RIGHT]). */
void tp_rone_motion_step(tp_rone_motion *m, int32_t dl, int32_t dr, tp_rone_lines out[2]);

#ifdef __cplusplus
}
#endif

#endif /* TRIPATROL_RONE_MOTION_H */
