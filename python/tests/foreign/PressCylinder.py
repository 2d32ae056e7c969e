"""A foreign EHA plant for the tests: a vertical press cylinder driven by a servo-pump.

Written independently of EhaPlant (crates/eha-plant) so that the tools are tried on a plant
they were not built around: other variable names (`rod_position`, not `x`; `pump_command`, not
`u`), its own units (pressures in bar, the motor speed in rpm), an Int32 and a Boolean parameter,
and a different structure: two chamber pressures integrated separately (no load-pressure model),
a charge circuit that holds the low-pressure side at the charge pressure (make-up check valves
feed it, a shuttle-selected flushing valve bleeds it to tank: the paper's Fig. 1, where EhaPlant
leaves the flushing valve off and lets the low side float), relief valves, Coulomb + viscous
friction, a first-order speed loop of the servo motor and soft end stops. With the low side
held, eq. (1) applies with V_c = the high-pressure chamber's volume (the paper's reading), not
EhaPlant's series compliance V_A V_B / (V_A + V_B). A pump-controlled double-rod cylinder
carrying a mass against gravity, as in the paper's Fig. 1, but sized differently (bore 90 mm,
rods 40 mm: 51 cm2 on each side; 900 kg; 80 cm3/rev at 200 rpm/V, so the 0.667 m/s cruise of
the default reference needs 12.5 V, inside the controller's default u_max = 15 V).

The position counts from the bottom stop (0 .. stroke_length = 1.2 m) and starts at 0.1 m: a
1 m reference motion fits with 0.1 m to either stop when it starts at 0.1 m (TrapezoidReference
`bottom` = 0.1).

Built into an FMI 3.0 co-simulation FMU with pythonfmu3 (python/tests/foreign/build.py).
"""
import math
import random

from pythonfmu3 import Boolean, Float64, Fmi3Causality, Fmi3Slave, Fmi3Variability, Int32
from pythonfmu3.unit import Unit

BAR = 1e5
RPM = 60.0 / (2.0 * math.pi)  # rpm per rad/s
GRAVITY = 9.81


class PressCylinder(Fmi3Slave):
    author = "keso_asmc test suite"
    description = ("Vertical press cylinder with a servo-pump (test plant, independent of EhaPlant): "
                   "two chambers, charge circuit with flushing valve, relief valves, friction, motor lag")

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.register_units([
            Unit("m", m=1), Unit("m3", m=3), Unit("Pa", kg=1, m=-1, s=-2), Unit("m/s", m=1, s=-1), Unit("V", kg=1, m=2, s=-3, A=-1),
            Unit("bar", kg=1, m=-1, s=-2, factor=1e5), Unit("rpm", s=-1, factor=2 * math.pi / 60),
            Unit("kg", kg=1), Unit("N", kg=1, m=1, s=-2), Unit("m2", m=2), Unit("s", s=1),
            Unit("cm3/rev", m=3, factor=1e-6 / (2 * math.pi)), Unit("rpm/V", s=-1, factor=2 * math.pi / 60),
        ])
        # Parameters (the names a user of this plant would see).
        self.bore_area = 5.1e-3          # m2, each side of the double-rod piston: pi/4 (90^2 - 40^2) mm2
        self.stroke_length = 1.2          # m
        self.dead_volume = 0.8e-3        # m3 per chamber, hoses included
        self.load_mass = 900.0           # kg, rod, platen and tool
        self.pump_displacement = 80.0    # cm3/rev
        self.motor_speed_gain = 200.0    # rpm/V
        self.motor_time_constant = 3e-3  # s
        self.fluid_bulk_modulus = 1.2e9  # Pa (the physics keeps SI; shown in the description)
        self.leakage_conductance = 3e-12  # m3/(s Pa) between the chambers
        self.viscous_friction = 2.0e3    # N s/m
        self.coulomb_friction = 400.0    # N
        self.relief_setting = 250.0      # bar
        self.charge_pressure = 10.0      # bar
        self.position_start = 0.1         # m above the bottom stop
        self.sensor_noise_std = 2e-5     # m
        self.sensor_noise_on = True      # Boolean parameter
        self.noise_seed = 7              # Int32 parameter
        # Int32 parameter: RK4 steps per communication step. 5 at 1 ms (0.2 ms steps): the fastest
        # modes (an open check valve at the top, beta g / V up to 1.8e3 1/s; the motor lag 333 1/s)
        # stay at lambda h <= 0.37; 20 changes the closed loop's max |e| by < 1 um, and a 10 s
        # closed loop with KesoAsmc takes about 2 s (fmpy, 1 ms steps).
        self.substeps = 5
        # Inputs.
        self.pump_command = 0.0          # V
        self.disturbance_force = 0.0     # N, down when positive
        # Outputs.
        self.rod_position = self.position_start
        self.rod_velocity = 0.0
        self.position_sensor = self.position_start
        self.pressure_cap_side = 0.0     # bar
        self.pressure_rod_side = 0.0     # bar
        self.motor_speed = 0.0           # rpm

        def param(name, unit=None, cls=Float64, description=None):
            kw = {"causality": Fmi3Causality.parameter, "variability": Fmi3Variability.tunable,
                  "description": description}
            if unit is not None:
                kw["unit"] = unit
            self.register_variable(cls(name, **kw))

        self.register_variable(Float64("time", causality=Fmi3Causality.independent,
                                       variability=Fmi3Variability.continuous))
        param("bore_area", "m2", description="Effective piston area of each side")
        param("stroke_length", "m")
        param("dead_volume", "m3", description="Volume of each chamber at zero stroke, hoses included")
        param("load_mass", "kg")
        param("pump_displacement", "cm3/rev")
        param("motor_speed_gain", "rpm/V")
        param("motor_time_constant", "s")
        param("fluid_bulk_modulus", "Pa", description="Effective bulk modulus (oil, hoses, entrained air)")
        param("leakage_conductance", description="Cross-port leakage [m3/(s Pa)]")
        param("viscous_friction", description="[N s/m]")
        param("coulomb_friction", "N")
        param("relief_setting", "bar")
        param("charge_pressure", "bar")
        param("position_start", "m")
        param("sensor_noise_std", "m")
        param("sensor_noise_on", cls=Boolean, description="Add white noise to position_sensor")
        param("noise_seed", cls=Int32, description="Seed of the sensor noise")
        param("substeps", cls=Int32, description="RK4 steps per communication step")
        self.register_variable(Float64("pump_command", causality=Fmi3Causality.input, unit="V",
                                       description="Speed command of the servo motor"))
        self.register_variable(Float64("disturbance_force", causality=Fmi3Causality.input, unit="N"))
        for name, unit, description in [
            ("rod_position", "m", "True rod position above the bottom stop"),
            ("rod_velocity", "m/s", None),
            ("position_sensor", "m", "Measured rod position (with sensor noise when on)"),
            ("pressure_cap_side", "bar", None),
            ("pressure_rod_side", "bar", None),
            ("motor_speed", "rpm", None),
        ]:
            self.register_variable(Float64(name, causality=Fmi3Causality.output, unit=unit,
                                           description=description))
        self._state = None
        self._rng = None

    def exit_initialization_mode(self):
        self._reset_state()

    def _reset_state(self):
        # Chambers start at the pressures that hold the load at rest.
        hold = self.load_mass * GRAVITY / self.bore_area
        p_b = self.charge_pressure * BAR
        p_a = p_b + hold
        self._state = [self.position_start, 0.0, p_a, p_b, 0.0]
        self._rng = random.Random(int(self.noise_seed))
        self._publish()

    def _derivatives(self, s, command):
        x, v, p_a, p_b, w = s
        area = self.bore_area
        v_a = self.dead_volume + area * x
        v_b = self.dead_volume + area * (self.stroke_length - x)
        d_pump = self.pump_displacement * 1e-6 / (2.0 * math.pi)  # m3/rad
        q_pump = d_pump * w
        q_leak = self.leakage_conductance * (p_a - p_b)
        relief, charge = self.relief_setting * BAR, self.charge_pressure * BAR
        g_relief = 2e-9  # m3/(s Pa): relief valves to tank, fully open slope
        # Charge circuit: make-up check valves (flow in below the charge pressure) and the
        # flushing valve (the shuttle, 2 bar wide, picks the lower-pressure chamber; it bleeds to
        # tank above the charge pressure) together hold the low side at the charge pressure
        # with a slope of g_charge both ways: beta g_charge / V = 1.6e3 1/s at mid-stroke, far
        # above the oil-column mode, so the low chamber is stiff in the control band.
        g_charge = 5e-9
        low_a = 0.5 - 0.5 * math.tanh((p_a - p_b) / (2.0 * BAR))  # 1 when A is the low side
        q_a = q_pump - q_leak + g_charge * max(charge - p_a, 0.0) - g_relief * max(p_a - relief, 0.0)
        q_b = -q_pump + q_leak + g_charge * max(charge - p_b, 0.0) - g_relief * max(p_b - relief, 0.0)
        q_a -= g_charge * low_a * max(p_a - charge, 0.0)
        q_b -= g_charge * (1.0 - low_a) * max(p_b - charge, 0.0)
        beta = self.fluid_bulk_modulus
        dp_a = beta / v_a * (q_a - area * v)
        dp_b = beta / v_b * (q_b + area * v)
        friction = self.viscous_friction * v + self.coulomb_friction * math.tanh(v / 1e-3)
        # Soft end stops: a spring-damper in contact that only pushes (it never holds the rod).
        stop = 0.0
        if x < 0.0:
            stop = max(-2e7 * x - 2e4 * v, 0.0)
        elif x > self.stroke_length:
            stop = min(-2e7 * (x - self.stroke_length) - 2e4 * v, 0.0)
        force = area * (p_a - p_b) - self.load_mass * GRAVITY - self.disturbance_force - friction + stop
        dv = force / self.load_mass
        w_cmd = self.motor_speed_gain / RPM * command
        dw = (w_cmd - w) / self.motor_time_constant
        return [v, dv, dp_a, dp_b, dw]

    def do_step(self, current_time, step_size):
        if self._state is None:
            self._reset_state()
        command = self.pump_command
        if not math.isfinite(command):
            return False
        n = max(int(self.substeps), 1)
        h = step_size / n
        s = self._state
        for _ in range(n):
            k1 = self._derivatives(s, command)
            k2 = self._derivatives([a + 0.5 * h * b for a, b in zip(s, k1)], command)
            k3 = self._derivatives([a + 0.5 * h * b for a, b in zip(s, k2)], command)
            k4 = self._derivatives([a + h * b for a, b in zip(s, k3)], command)
            s = [a + h / 6.0 * (b1 + 2 * b2 + 2 * b3 + b4) for a, b1, b2, b3, b4 in zip(s, k1, k2, k3, k4)]
        self._state = s
        self._publish()
        return True

    def _publish(self):
        x, v, p_a, p_b, w = self._state
        self.rod_position = x
        self.rod_velocity = v
        noise = self._rng.gauss(0.0, self.sensor_noise_std) if self.sensor_noise_on else 0.0
        self.position_sensor = x + noise
        self.pressure_cap_side = p_a / BAR
        self.pressure_rod_side = p_b / BAR
        self.motor_speed = w * RPM
