"""The compiled step of gait.GaitController (paper §7, Figure 4) on flat ground without
``balance: capture``: the phase clock, the gait choice and blend, the stride frequency,
every leg's automaton with Raibert's set-down points, slips and jams, the swing
trajectories and the sway of static gaits.

It is the block's plain-Python update (``GaitController._update_python``, its twin)
operation for operation, in the same order, so that the floats are the same to the last
bit: Python's ``min``/``max`` are written out as the comparisons they make, sums left to
right, ``math.hypot`` is CPython's (:func:`.leg_kinematics.py_hypot`).

Everything the step reads and writes but its inputs is in the rows of one array (few
arguments: numba's call costs per argument), :data:`HEADER`: the constants, the swing
state in two halves (a step reads one and writes the other, so that a state can be
stepped from again) and the rows of outputs the block hands on, one a step.
"""
from __future__ import annotations

import math

from numba import types

from gaitflow.blocks.kernels.jit import njit
from gaitflow.blocks.kernels.leg_kinematics import py_hypot

STANCE, LIFT, PLACE, JAMMED = 4.0, 1.0, 2.0, 3.0
#: Entries of the parameters' row: sample period, blend step, k_velocity,
#: slide_speed, stand_speed, k_sway, jam_recovery_time, swing_height, the ground's height.
PAR = H, BLEND_STEP, K_VELOCITY, SLIDE_SPEED, STAND_SPEED, K_SWAY, RECOVERY, SWING_HEIGHT, FLAT_Z = range(9)
#: Columns of a leg's row of constants: the stance offset's (x, y) in the body frame, the set-down point's bounds (90 % of the reach) and the operational range
#: (forward, backward as a negative number, sideways).
LEG = OX, OY, FWD_LO, FWD_HI, LAT_LO, LAT_HI, REACH_FWD, BACK, REACH_LAT = range(9)
#: Columns of a gait's row: duty factor, the speeds it is kept between,
#: its speed band, the stride frequency's a and b (a + b speed), the legs' phase offsets.
GAIT = DUTY, KEEP_LO, KEEP_HI, BAND_LO, BAND_HI, FREQ_A, FREQ_B, PHASES = range(8)
#: Columns of a leg's swing state: where it left the ground (3), the centre of its
#: swing (3), the time a jam still recovers, its automaton state (Figure 4's number), its
#: foot (3); then the step's scratch: the set-down point (2).
WORK = START, MID, JAM_LEFT, STATE, FOOT, SET_DOWN, N_WORK = 0, 3, 6, 7, 8, 11, 13
#: Bits of the step's flags: which parts of the state changed (the legs' automaton states,
#: start, mid, jam_left; v_body; beta, target or the jam count); the legs that jammed at
#: this step are the bits from JAMMED_LEGS up (leg i: 1 << (JAMMED_LEGS + i)).
STATE_CHANGED, START_CHANGED, MID_CHANGED, JAM_CHANGED, V_CHANGED, GAIT_CHANGED, JAMMED_LEGS = 1, 2, 4, 8, 16, 32, 6

#: The first row of the step's buffer (:func:`layout`): the legs, the gaits, the rows of
#: outputs, the first rows of the swing state and of the outputs, the buffer's rows; the
#: half of the swing state to step from and the row of outputs to write (the step sets
#: them to the next ones). Then a row of parameters (:data:`PAR`), a row per leg
#: (:data:`LEG`), a row per gait (:data:`GAIT`), the two halves of the swing state (a row
#: per leg, :data:`WORK`, and one of :data:`CLOCK`), the rows of outputs.
HEADER = N_LEGS, N_GAITS, N_ROWS, AT_WORK, AT_OUT, END, SIDE, ROW = range(8)
#: Columns of the row after the legs' in a half of the swing state: the clock's and the
#: gait's state, and v_body.
CLOCK = PHI, BETA, TARGET, JAM_COUNT, VX, VY = range(6)

_IN1 = types.Array(types.float64, 1, "A", readonly=True)
#: c, c_dot, rpy, omega, v_d, slip, f_cmd, buffer
SIGNATURE = (_IN1, _IN1, _IN1, _IN1, _IN1, types.Array(types.boolean, 1, "A", readonly=True),
             types.Array(types.float64, 2, "A", readonly=True), types.float64[:, ::1])


def layout(n_legs: int, n_gaits: int, n_rows: int) -> tuple[list[int], int]:
    """The step's buffer's first row (:data:`HEADER`, side and row 0) and its width: rows
    of constants, the two halves of the swing state (n_legs + 1 rows each) and n_rows
    rows of outputs (the feet, 3 n_legs, the phases, n_legs, v_body, 2)."""
    work = 2 + n_legs + n_gaits
    out = work + 2 * (n_legs + 1)
    width = max(len(HEADER), len(PAR), len(LEG), PHASES + n_legs, N_WORK, 4 * n_legs + 2)
    return [n_legs, n_gaits, n_rows, work, out, out + n_rows, 0, 0], width


@njit(signature=SIGNATURE)
def gait_step(c, c_dot, rpy, omega, v_d, slip, f_cmd, buf):
    """One step of the gait controller in the buffer ``buf`` (:data:`HEADER`): from the
    swing state's half ``side`` (the legs' rows :data:`WORK`, the clock's :data:`CLOCK`)
    into the other; into the output row ``row``: the feet (3 n, leg by leg), the legs'
    phases (n), v_body (2). Returns (phi, freq, flags: :data:`STATE_CHANGED` ..., the legs
    that jammed; -1 for inputs of other sizes than the legs', nothing done): what else
    changed is read from the buffer."""
    n, n_gaits, n_rows = int(buf[0, N_LEGS]), int(buf[0, N_GAITS]), int(buf[0, N_ROWS])
    at_work, at_out, end = int(buf[0, AT_WORK]), int(buf[0, AT_OUT]), int(buf[0, END])
    side, row = int(buf[0, SIDE]), int(buf[0, ROW])
    if (slip.shape[0] != n or f_cmd.shape[0] != n or f_cmd.shape[1] != 3 or c.shape[0] != 3 or c_dot.shape[0] != 3
            or rpy.shape[0] != 3 or omega.shape[0] != 3 or v_d.shape[0] != 2 or buf.shape[0] != end
            or row >= n_rows or buf.shape[1] < 4 * n + 2):
        return 0.0, 0.0, -1
    par, legs, gaits = buf[1], buf[2:2 + n], buf[2 + n:at_work]
    old = buf[at_work + side * (n + 1):at_work + (side + 1) * (n + 1)]
    new = buf[at_work + (1 - side) * (n + 1):at_work + (2 - side) * (n + 1)]
    out = buf[at_out + row]
    phi0, beta, target_f, jams = old[n, PHI], old[n, BETA], old[n, TARGET], old[n, JAM_COUNT]
    for k in range(n + 1):          # (loops: numba's slice assignment costs seconds of compile)
        for col in range(N_WORK):
            new[k, col] = old[k, col]
    h = par[H]
    cx, cy = c[0], c[1]
    vx, vy = c_dot[0], c_dot[1]
    vdx, vdy = v_d[0], v_d[1]
    roll, pitch, yaw = rpy[0], rpy[1], rpy[2]
    speed = py_hypot(vx, vy)
    speed_cmd = py_hypot(vdx, vdy)
    # the gait: up when faster than its band, down when body and command are slower
    target = int(target_f)
    if speed > gaits[target, KEEP_HI] or speed < gaits[target, KEEP_LO]:
        if target + 1 < n_gaits and speed > gaits[target, BAND_HI]:
            target = target + 1
        elif target > 0 and (speed_cmd if speed_cmd > speed else speed) < gaits[target, BAND_LO]:
            target = target - 1
    step = par[BLEND_STEP]
    if target > beta:
        beta = beta + step
        beta = float(target) if target < beta else beta
    else:
        beta = beta - step
        beta = float(target) if target > beta else beta
    # the blend at beta: gait i, a share a of gait j
    if beta == math.floor(beta) and 0.0 <= beta and beta < n_gaits:     # in one gait
        i, j, a = int(beta), 0, 0.0
    else:
        i = min(int(math.floor(beta)), n_gaits - 1)
        j = min(i + 1, n_gaits - 1)
        a = beta - i
    duty = gaits[i, DUTY] if a == 0.0 else (1 - a) * gaits[i, DUTY] + a * gaits[j, DUTY]
    # world yaw rate: third row of R (Z-Y-X) times omega_B
    wz = -math.sin(pitch) * omega[0] + math.cos(pitch) * (math.sin(roll) * omega[1] + math.cos(roll) * omega[2])
    # the stride frequency follows the fastest hip's speed |v + wz x a|
    cyaw, syaw = math.cos(yaw), math.sin(yaw)
    hip2 = speed * speed
    for k in range(n):
        ox, oy = legs[k, OX], legs[k, OY]
        ax, ay = cyaw * ox - syaw * oy, syaw * ox + cyaw * oy
        hx, hy = vx - wz * ay, vy + wz * ax
        s2 = hx * hx + hy * hy
        hip2 = s2 if s2 > hip2 else hip2
    hip = math.sqrt(hip2)
    if a == 0.0:
        freq = gaits[i, FREQ_A] + gaits[i, FREQ_B] * hip
    else:
        freq = (1 - a) * (gaits[i, FREQ_A] + gaits[i, FREQ_B] * hip) + a * (gaits[j, FREQ_A] + gaits[j, FREQ_B] * hip)
    phi = (phi0 + freq * h) % 1.0
    t_stance = duty / freq
    # standing: the command and the body's speed along its heading (not its sway) slow
    stand_speed = par[STAND_SPEED]
    stand = stand_speed > 0.0 and abs(cyaw * vx + syaw * vy) < stand_speed and speed_cmd < stand_speed
    if stand:
        down = True
        for k in range(n):
            down = down and old[k, STATE] == STANCE
        if down:
            phi = phi0          # every foot down: the clock waits at the lift-off
    kv = par[K_VELOCITY]
    ex, ey = kv * (vx - vdx), kv * (vy - vdy)
    slipping = False
    for k in range(n):
        slipping = slipping or slip[k]
    flat = par[FLAT_Z]
    half_stance = 0.5 * t_stance
    denom = 1.0 - duty
    denom = 1e-6 if 1e-6 > denom else denom
    lift, recovery = par[SWING_HEIGHT], par[RECOVERY]
    flags = 0
    for k in range(n):
        if a == 0.0:
            offset = gaits[i, PHASES + k]
        else:
            p_i, p_j = gaits[i, PHASES + k], gaits[j, PHASES + k]
            offset = (p_i + a * ((p_j - p_i + 0.5) % 1.0 - 0.5)) % 1.0
        q = (phi - offset) % 1.0
        out[3 * n + k] = q
        ox, oy = legs[k, OX], legs[k, OY]
        ax, ay = cyaw * ox - syaw * oy, syaw * ox + cyaw * oy
        hx, hy = vx - wz * ay, vy + wz * ax
        nx, ny = cx + ax, cy + ay
        in_stance = q < duty
        st = st_old = new[k, STATE]
        jammed_now = False
        f0, f1, f2 = old[k, FOOT], old[k, FOOT + 1], old[k, FOOT + 2]
        if st == STANCE:
            slid = slipping and slip[k]
            if slid:                            # a slipping foot slides along its push
                px, py = -f_cmd[k, 0], -f_cmd[k, 1]
                norm = py_hypot(px, py)
                slid = norm > 1e-9
                if slid:
                    step_len = par[SLIDE_SPEED] * h / norm
                    f0, f1 = f0 + px * step_len, f1 + py * step_len
            fx, fy = f0 - nx, f1 - ny
            fwd, lat = cyaw * fx + syaw * fy, -syaw * fx + cyaw * fy
            if fwd > legs[k, REACH_FWD] or fwd < legs[k, BACK] or abs(lat) > legs[k, REACH_LAT]:
                st = JAMMED                     # 4 -> 3: out of the operational range
                new[k, START], new[k, START + 1], new[k, START + 2] = f0, f1, f2
                jams += 1
                jammed_now = True
                flags |= START_CHANGED | (1 << (JAMMED_LEGS + k))
            elif not in_stance and not stand:
                st = LIFT                       # 4 -> 1: the duty interval is over
                new[k, START], new[k, START + 1], new[k, START + 2] = f0, f1, f2
                flags |= START_CHANGED
            if slid:                            # re-grounded where it slid to
                new[k, FOOT], new[k, FOOT + 1], new[k, FOOT + 2] = f0, f1, flat
        jam_old = new[k, JAM_LEFT]
        jam_new = 0.0
        if st != STANCE or not in_stance:      # (a foot that is down and stays down is done)
            # feet go half a stance ahead of where the hip will be at touchdown (Raibert),
            # inside 90 % of the reach
            tt = (0.0 if in_stance else (1.0 - q) / freq) + half_stance
            dx = nx + hx * tt + ex - nx
            dy = ny + hy * tt + ey - ny
            fwd, lat = cyaw * dx + syaw * dy, -syaw * dx + cyaw * dy
            lo, hi = legs[k, FWD_LO], legs[k, FWD_HI]
            fwd = lo if lo > fwd else fwd
            fwd = hi if hi < fwd else fwd
            lo, hi = legs[k, LAT_LO], legs[k, LAT_HI]
            lat = lo if lo > lat else lat
            lat = hi if hi < lat else lat
            sx, sy = nx + cyaw * fwd - syaw * lat, ny + syaw * fwd + cyaw * lat
            new[k, SET_DOWN], new[k, SET_DOWN + 1] = sx, sy
            prog = (q - duty) / denom
            prog = 0.0 if 0.0 > prog else 1.0 if 1.0 < prog else prog
            if st == LIFT and prog >= 0.5:      # 1 -> 2: the centre of the swing
                st = PLACE
                new[k, MID], new[k, MID + 1], new[k, MID + 2] = nx, ny, flat
                flags |= MID_CHANGED
            if (st == LIFT or st == PLACE) and in_stance:   # 2 -> 4: set the foot down
                st = STANCE
                new[k, FOOT], new[k, FOOT + 1], new[k, FOOT + 2] = sx, sy, flat
            left = 0.0
            if st == JAMMED:
                left = recovery if jammed_now else jam_old - h   # time it still recovers
                if left <= 0.0:                 # 3 -> 4: safe again, near the centre
                    st = STANCE
                    new[k, FOOT], new[k, FOOT + 1], new[k, FOOT + 2] = nx, ny, flat
                else:
                    jam_new = left
            if st != STANCE:
                # in the air: between two ground points, lifted swing_height x shape; the
                # blend between them is smoothstep(r) = 3 r^2 - 2 r^3, r clamped to [0, 1]
                if st == LIFT:
                    col, bx, by = START, nx, ny
                    r, shape = 2.0 * prog, 0.5 * (1.0 - math.cos(math.pi * prog))
                elif st == PLACE:
                    col, bx, by = MID, sx, sy
                    r = 2.0 * prog - 1.0
                    shape = 0.5 * (1.0 + math.cos(math.pi * r))
                else:                           # jammed (or a state set from outside that is none of the four)
                    if st != JAMMED:
                        left = jam_old - h
                    col, bx, by = START, nx, ny
                    r = 1.0 - left / recovery
                    r = 0.0 if 0.0 > r else r
                    r = 1.0 if 1.0 < r else r
                    shape = math.sin(math.pi * r)
                r = 0.0 if 0.0 > r else 1.0 if 1.0 < r else r
                blend = r * r * (3.0 - 2.0 * r)
                a0, a1, a2 = new[k, col], new[k, col + 1], new[k, col + 2]
                base = a2 + (flat - a2) * blend
                new[k, FOOT], new[k, FOOT + 1] = a0 + (bx - a0) * blend, a1 + (by - a1) * blend
                new[k, FOOT + 2] = (base if base > flat else flat) + lift * shape
        if jam_new != jam_old:
            flags |= JAM_CHANGED
        new[k, JAM_LEFT] = jam_new
        if st != st_old:
            flags |= STATE_CHANGED
            new[k, STATE] = st
    for k in range(n):
        out[3 * k], out[3 * k + 1], out[3 * k + 2] = new[k, FOOT], new[k, FOOT + 1], new[k, FOOT + 2]
    v_x, v_y = vdx, vdy
    if duty > 0.5 and par[K_SWAY] > 0.0:       # else none (a trot balances dynamically)
        weight = (duty - 0.5) / 0.25
        weight = 0.0 if 0.0 > weight else weight
        weight = 1.0 if 1.0 < weight else weight
        weight = weight * par[K_SWAY]
        next_lift, latest = -1, 0.0         # the stance foot latest in its stride (the first of equals)
        for k in range(n):
            if new[k, STATE] == STANCE and (next_lift < 0 or out[3 * n + k] > latest):
                next_lift, latest = k, out[3 * n + k]
        if weight != 0.0 and next_lift >= 0:
            # toward the centroid of the next support (swing feet at their set-down points)
            sum_x, sum_y = 0.0, 0.0
            for k in range(n):
                if k != next_lift:
                    if new[k, STATE] == STANCE:
                        sum_x, sum_y = sum_x + new[k, FOOT], sum_y + new[k, FOOT + 1]
                    else:
                        sum_x, sum_y = sum_x + new[k, SET_DOWN], sum_y + new[k, SET_DOWN + 1]
            ox = sum_x / (n - 1) - cx
            oy = sum_y / (n - 1) - cy
            lateral = weight * (-syaw * ox + cyaw * oy)
            v_x, v_y = vdx - syaw * lateral, vdy + cyaw * lateral
    out[4 * n], out[4 * n + 1] = v_x, v_y
    if not (beta == old[n, BETA] and target == old[n, TARGET] and jams == old[n, JAM_COUNT]):
        flags |= GAIT_CHANGED
    new[n, PHI], new[n, BETA], new[n, TARGET], new[n, JAM_COUNT] = phi, beta, target, jams
    if not (v_x == old[n, VX] and v_y == old[n, VY]):
        flags |= V_CHANGED
    new[n, VX], new[n, VY] = v_x, v_y
    buf[0, SIDE], buf[0, ROW] = 1 - side, row + 1
    return phi, freq, flags
