"""The wind the rider meets: a mean wind, an IEC extreme operating gust, seeded turbulence.

Packed after the catenary's warm start in ``P`` (``dynamics.pack``), as a block the kernels
read with :func:`wind_at`, in the paper's coordinates ``(a, y, f)`` (``f`` down):

* the mean wind: ``resistance.wind_speed`` along the line plus ``wind.speed`` toward
  ``wind.direction`` (degrees from the line, counter-clockwise seen from above: 0 a tailwind,
  90 toward +y), and ``wind.vertical`` up;
* the extreme operating gust of IEC 61400-1 (ed. 3, 6.3.2.2) along ``wind.gust_direction``:
  ``V(t) = V - 0.37 V_gust sin(3 pi tau / T) (1 - cos(2 pi tau / T))`` for ``0 <= tau = t -
  t_gust <= T``, with ``V_gust = 3.3 sigma_1``, ``sigma_1 = I_ref (0.75 V + 5.6 m/s)`` (the
  standard's formula with the rotor diameter D -> 0: a rider is small against the turbulence
  scale; the V_e1 bound needs the site's extreme wind and is not applied) unless
  ``wind.gust_speed`` gives it;
* turbulence: three independent Kaimal spectra ``S(f) = 4 sigma^2 (L/V) / (1 + 6 f L/V)^(5/3)``
  (IEC 61400-1 ed. 3 annex B, ed. 4 annex C: ``sigma_v = 0.8 sigma_u``, ``sigma_w = 0.5
  sigma_u``, ``L_v = L_u / 3``, ``L_w = (0.66 / 8.1) L_u``), as a time series at a fixed point
  (seeded random phases, inverse FFT, 0.05 s apart, periodic over its length), in the mean
  wind's frame, read between the samples by the periodic cubic B-spline through them.

The rider meets all of it.  A cable with weight carries the crosswind's load
(:func:`cable_load`, ``cable.diameter``), which tilts each segment's plane (``core/catenary3``):
the mean wind's, or with an extreme operating gust the strongest across-line wind of mean plus
gust, held all ride long (quasi-static, the gust's peak); the turbulence acts on the rider alone.
"""

import math

import numpy as np

from slide_sim.core._jit import njit

I_REF = {'A': 0.16, 'B': 0.14, 'C': 0.12}
TURBULENCE_DT = 0.05  # s between turbulence samples
# Layout of the block (offsets from its start).
(B_MEAN_A, B_MEAN_Y, B_MEAN_F, B_GUST, B_T0, B_T, B_GA, B_GY, B_N, B_DT) = range(10)
N_HEAD = 10


def eog_shape(tau_over_t):
    """Return the EOG's shape ``s = -0.37 sin(3 pi u) (1 - cos(2 pi u))`` at ``u = tau / T``."""
    return -0.37 * np.sin(3.0 * np.pi * tau_over_t) * (1.0 - np.cos(2.0 * np.pi * tau_over_t))


# The shape's extremes over the gust: the peak +0.74 at T/2 and the dips (about -0.27) either
# side of it, read off a grid of 2e5 steps (the dip's value to ~1e-10).
_U = np.linspace(0.0, 1.0, 200001)
EOG_PEAK = float(eog_shape(0.5))
EOG_DIP = float(eog_shape(_U).min())
del _U


def direction(degrees: float) -> tuple[float, float]:
    """Return ``(cos, sin)`` of a wind direction in degrees, exact at multiples of 90.

    A headwind (180) or a tailwind (0, 360) has no component across the line at all, not a
    rounding residue of 1e-16 m/s that would switch a planar run to the 3D model.
    """
    quarter, rest = divmod(degrees, 90.0)
    if rest == 0.0:
        return ((1.0, 0.0), (0.0, 1.0), (-1.0, 0.0), (0.0, -1.0))[int(quarter) % 4]
    d = math.radians(degrees)
    return math.cos(d), math.sin(d)


def mean_wind(params) -> tuple[float, float, float]:
    """Return the mean wind in paper coordinates ``(a, y, f)``, m/s (``f`` down)."""
    cos_d, sin_d = direction(params['wind.direction'])
    speed = params['wind.speed']
    along = params['resistance.wind_speed'] + speed * cos_d
    across = speed * sin_d
    return along, across, -params['wind.vertical']


def cable_wind_across(params) -> float:
    """Return the across-line wind the cable is loaded by, m/s toward +y.

    The mean wind's y component; with an extreme operating gust (``wind.gust = eog``) the
    strongest of ``V_y + s V_gust sin(gamma)`` over the gust's shape ``s`` (its peak +0.74 or
    its dip, whichever gives the larger ``|V_y|``): the gust's peak as a quasi-static load.
    """
    _, across, _ = mean_wind(params)
    if params['wind.gust'] != 'eog':
        return across
    gy = gust_speed(params) * direction(params['wind.gust_direction'])[1]
    return max((across + EOG_PEAK * gy, across + EOG_DIP * gy, across), key=abs)


def cable_load(params) -> float:
    """Return the crosswind's load on the cable, N/m toward +y (``core/catenary3``).

    ``1/2 rho C_d d |V_y| V_y`` with ``V_y`` of :func:`cable_wind_across`: the wind's
    component across the line on the cable's projected area (a crosswind meets the cable,
    which runs along the line, side-on), held constant over the run; 0 on a massless cable,
    whose load the model leaves out with its weight.
    """
    if params['cable.mass_per_length'] <= 0.0:
        return 0.0
    across = cable_wind_across(params)
    return (0.5 * params['resistance.air_density'] * params['cable.drag_coefficient']
            * params['cable.diameter'] * abs(across) * across)


def gust_speed(params) -> float:
    """``V_gust`` of the extreme operating gust, m/s (``wind.gust_speed``, or the class's)."""
    if params['wind.gust_speed'] > 0.0:
        return params['wind.gust_speed']
    a, y, _ = mean_wind(params)
    sigma1 = I_REF[params['wind.turbulence_class']] * (0.75 * math.hypot(a, y) + 5.6)
    return 3.3 * sigma1


def kaimal_series(n: int, dt: float, sigma: float, length: float, speed: float,
                  rng: np.random.Generator) -> np.ndarray:
    """Return a periodic series of ``n`` samples with the Kaimal spectrum and variance sigma^2."""
    freq = np.fft.rfftfreq(n, dt)[1:]
    scale = length / max(speed, 0.1)
    psd = 4.0 * sigma * sigma * scale / (1.0 + 6.0 * freq * scale) ** (5.0 / 3.0)
    df = 1.0 / (n * dt)
    amplitude = np.sqrt(psd * df / 2.0)   # a one-sided spectrum split into its two halves
    phase = rng.uniform(0.0, 2.0 * np.pi, len(freq))
    spectrum = np.concatenate(([0.0], amplitude * np.exp(1j * phase))) * n
    return np.fft.irfft(spectrum, n)


def turbulence(params) -> np.ndarray:
    """Return the turbulence as an ``(n, 3)`` array in paper coordinates, m/s (empty when off)."""
    intensity = params['wind.turbulence_intensity']
    a, y, _ = mean_wind(params)
    speed = math.hypot(a, y)
    if intensity <= 0.0 or speed <= 0.0:
        return np.zeros((0, 3))
    duration = params['sim.duration'] if params['sim.duration'] > 0.0 else 600.0
    n = 2 * int(math.ceil((duration + 1.0) / (2.0 * TURBULENCE_DT)))
    rng = np.random.Generator(np.random.PCG64(params['wind.turbulence_seed']))
    sigma = intensity * speed
    length = params['wind.turbulence_length']
    u = kaimal_series(n, TURBULENCE_DT, sigma, length, speed, rng)
    v = kaimal_series(n, TURBULENCE_DT, 0.8 * sigma, length / 3.0, speed, rng)
    w = kaimal_series(n, TURBULENCE_DT, 0.5 * sigma, (0.66 / 8.1) * length, speed, rng)
    ca, sa = a / speed, y / speed          # the mean wind's direction in the line frame
    return np.column_stack((ca * u - sa * v, sa * u + ca * v, -w))


def block(params) -> np.ndarray:
    """Pack the wind of ``params`` into the block :func:`wind_at` reads."""
    a, y, f = mean_wind(params)
    head = np.zeros(N_HEAD)
    head[B_MEAN_A], head[B_MEAN_Y], head[B_MEAN_F] = a, y, f
    if params['wind.gust'] == 'eog':
        cos_g, sin_g = direction(params['wind.gust_direction'])
        vg = gust_speed(params)
        head[B_GUST] = 1.0
        head[B_T0] = params['wind.gust_time']
        head[B_T] = params['wind.gust_period']
        head[B_GA], head[B_GY] = vg * cos_g, vg * sin_g
    series = turbulence(params)
    head[B_N] = len(series)
    head[B_DT] = TURBULENCE_DT
    return np.concatenate((head, spline_coefficients(series).ravel()))


def spline_coefficients(series: np.ndarray) -> np.ndarray:
    """Return the periodic cubic B-spline coefficients that interpolate ``series`` (per column).

    The spline through coefficients c takes the value ``(c[k-1] + 4 c[k] + c[k+1]) / 6`` at
    sample k; on a periodic series that circulant system is diagonal in Fourier space.
    """
    n = len(series)
    if n == 0:
        return series
    k = np.arange(n // 2 + 1)
    gain = 6.0 / (4.0 + 2.0 * np.cos(2.0 * np.pi * k / n))
    return np.fft.irfft(np.fft.rfft(series, axis=0) * gain[:, None], n=n, axis=0)


def lateral(params) -> bool:
    """Whether the wind of ``params`` pushes across the line (it ever has a y component)."""
    _, y, _ = mean_wind(params)
    gust = (params['wind.gust'] != 'none'
            and direction(params['wind.gust_direction'])[1] != 0.0)
    return y != 0.0 or gust or len(turbulence(params)) > 0


@njit
def wind_at(t, P, o):
    """Return the wind at simulated time ``t`` from the block at ``P[o:]``: ``(a, y, f)``, m/s."""
    wa, wy, wf = P[o + B_MEAN_A], P[o + B_MEAN_Y], P[o + B_MEAN_F]
    if P[o + B_GUST] != 0.0:
        tau = t - P[o + B_T0]
        period = P[o + B_T]
        if 0.0 <= tau <= period:
            shape = -0.37 * math.sin(3.0 * math.pi * tau / period) * (
                1.0 - math.cos(2.0 * math.pi * tau / period))
            wa += shape * P[o + B_GA]
            wy += shape * P[o + B_GY]
    n = int(P[o + B_N])
    if n > 0:
        # The periodic cubic B-spline through the samples (its coefficients from
        # spline_coefficients): twice continuously differentiable, so the integrator's error
        # control does not stop at every sample (linear interpolation's kinks cost about a
        # step each, 20 a second: 5270 steps for a 60 s ride against 1394).
        x = t / P[o + B_DT]
        k = int(math.floor(x))
        w = x - k
        w2 = w * w
        w3 = w2 * w
        c0 = (1.0 - w) ** 3 / 6.0
        c1 = (3.0 * w3 - 6.0 * w2 + 4.0) / 6.0
        c2 = (-3.0 * w3 + 3.0 * w2 + 3.0 * w + 1.0) / 6.0
        c3 = w3 / 6.0
        base = o + N_HEAD
        i0, i1, i2, i3 = (k - 1) % n, k % n, (k + 1) % n, (k + 2) % n
        for j in range(3):
            value = (c0 * P[base + 3 * i0 + j] + c1 * P[base + 3 * i1 + j]
                     + c2 * P[base + 3 * i2 + j] + c3 * P[base + 3 * i3 + j])
            if j == 0:
                wa += value
            elif j == 1:
                wy += value
            else:
                wf += value
    return wa, wy, wf
