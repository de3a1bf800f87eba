<!--
  The pitch-roll arm (thesis ch. 3, Appendix A.4) as a MuJoCo model for hal.backend mujoco.
  Derivation of every number: docs/mujoco.md. Units SI; world z up, gravity -z.

  Frames at q = (0, 0): world = frame 0 = frame 1 = sensor frame orientation (3-7).
    pitch (joint 1): about -y through the origin, so that (3-1) holds.
    roll  (joint 2): about the link's z axis, through frame 2's origin at z = L1 = 0.194 m.
    tool point: frame 2 + (L2, 0, 0), L2 = 0.259 m.
  Link 1 (origin .. frame 2) is massless as in A.4. Link 2 (everything the roll joint turns)
  is the thesis's five parts, 2.329 kg, COM (0.0096, 0, -0.058) from frame 2 (App. B.1),
  split at the JR3's mounting face (z = -0.015 in frame 2) into
    roll_link: motor + harmonic drive, bottom plate, JR3 body    1.896 kg
    tool:      top plate + bar, what the JR3 carries             0.433 kg (4.2434 N at g = 9.8)
  and inertias chosen so that link 2 reproduces (A-14): H11 = 0.055 + 0.004 cos^2 q2,
  H12 = 0.003 sin q2, H22 = 0.005 (rigid body), g = (-3.104 s1 + 0.219 c1 c2, -0.219 s1 s2).
  Rotor inertia reflected through the gearing (A-15) as armature N_i^2 I_m, I_m = 3.74e-5:
  161^2 I_m = 0.9694454 (pitch), 160^2 I_m = 0.95744 (roll). Friction of the sim configs'
  (3-8) plant: viscous 0.25 N m s/rad as damping, dry 0.25 N m as frictionloss, its
  constraint's time constant the shortest MuJoCo allows (solreffriction below;
  docs/mujoco.md, "Friction and its score").
-->
<mujoco model="pitch_roll">
  <compiler angle="radian" autolimits="true" inertiafromgeom="false"/>
  <!-- timestep is set by armd: control period / sim.substeps -->
  <option timestep="0.000333333333333333" integrator="RK4" gravity="0 0 -9.8"/>

  <default>
    <geom contype="0" conaffinity="0" condim="1" density="0"/>
    <joint limited="false"/>
  </default>

  <worldbody>
    <!-- The wall: placed, stiffened (solref from sim.wall.stiffness_n_m) and switched on by
         armd from sim.wall; until then it collides with nothing. A flat, small impedance
         d = 0.01 makes MuJoCo's soft contact a spring-damper on the arm's own mass (a large
         d would also scale the contact-normal dynamics by 1 / (1 - d), docs/mujoco.md). Its
         priority makes the contact use its solref/solimp, not a mix with the tool's. -->
    <geom name="wall" type="box" size="0.5 0.5 0.05" pos="0 0 -5" rgba="0.6 0.6 0.6 0.4"
          contype="0" conaffinity="0" condim="1" priority="1" solimp="0.01 0.01 0.001 0.5 2"/>

    <body name="pitch_link" pos="0 0 0">
      <!-- frictionloss is a soft constraint on the joint's acceleration: its force opposes
           qacc_unconstrained + b qvel, b = 2 / (dmax timeconst), not qvel alone. At MuJoCo's
           default timeconst 0.02 s (b = 105/s) the test gains' 250 Hz, ~25 N m command
           ripple flips it every half-cycle up to |qvel| ~ 0.3 rad/s, so while tracking
           (4-9) it pushed along the motion for part of each cycle and gave 0.03-0.08 N m of its
           0.25 N m on average. 2 control periods (1 / 1500 s, the least MuJoCo's refsafe
           allows at sim.substeps 1; b = 15000/s with d = 0.2) flip it only below ~0.002
           rad/s, where the ripple's own velocity swing (0.02 rad/s) reverses a Coulomb
           friction anyway. The impedance
           d (solimpfriction, flat) sets the damping that regularises the step at rest,
           2 H / ((1 - d) timeconst): 3750 N m s/rad (0.25 N m at 7e-5 rad/s) at d = 0.2,
           the least this timeconst allows being 3000; MuJoCo's default 0.9 makes it 30000,
           and the joint then sticks within one encoder count under the position loop. -->
      <joint name="pitch" type="hinge" pos="0 0 0" axis="0 -1 0"
             armature="0.9694454" damping="0.25" frictionloss="0.25" solreffriction="0.000666666666666667 1" solimpfriction="0.2 0.2 0.001"/>
      <!-- Massless in A.4; MuJoCo needs a moving body to have some mass and inertia. -->
      <inertial pos="0 0 0" mass="1e-9" diaginertia="1e-12 1e-12 1e-12"/>
      <geom type="capsule" fromto="0 0 0 0 0 0.12" size="0.02" rgba="0.3 0.3 0.8 1"/>

      <body name="roll_link" pos="0 0 0.194">
        <joint name="roll" type="hinge" pos="0 0 0" axis="0 0 1"
               armature="0.95744" damping="0.25" frictionloss="0.25" solreffriction="0.000666666666666667 1" solimpfriction="0.2 0.2 0.001"/>
        <inertial pos="-4.303797468e-05 0 -0.07015875527" mass="1.896"
                  fullinertia="0.01023431113 0.01028209662 0.0007098214881 0 0.001343254554 0"/>
        <geom type="cylinder" pos="0 0 -0.099" size="0.039 0.0235" rgba="0.2 0.2 0.2 1"/>
        <geom type="cylinder" pos="0 0 -0.036" size="0.04 0.021" rgba="0.7 0.7 0.7 1"/>

        <!-- The JR3's mounting face: the tool body's origin, axes = the sensor frame. -->
        <body name="tool" pos="0 0 -0.015">
          <inertial pos="0.05182448037 0 0.010240184758" mass="0.433"
                    fullinertia="0.0001808631041 0.002970132765 0.003127233661 0 -0.000106810254 0"/>
          <site name="jr3" pos="0 0 0" size="0.005"/>
          <!-- The hand's point of application: a massless body at the tool point, so that
               xfrc_applied (a force at a body's centre of mass) acts exactly there at every
               RK4 stage. Its 1e-9 kg is in the model's truth like every other body. -->
          <body name="hand" pos="0.259 0 0.015">
            <inertial pos="0 0 0" mass="1e-9" diaginertia="1e-12 1e-12 1e-12"/>
            <site name="tool_point" pos="0 0 0" size="0.004"/>
          </body>
          <geom type="box" pos="0.11 0 0.015" size="0.149 0.0195 0.0035" rgba="0.8 0.5 0.2 1"/>
          <!-- The tool's contact: a sphere centred on the tool point. armd offsets the wall by
               its radius, so the contact's depth is the tool point's penetration; a sphere
               against a box face measures depth right only up to its radius, hence 25 mm
               (1250 N at 5e4 N/m), and its normal force always acts through the tool point. -->
          <geom name="tool_tip" type="sphere" pos="0.259 0 0.015" size="0.025"
                contype="1" conaffinity="1" condim="1"/>
        </body>
      </body>
    </body>
  </worldbody>

  <sensor>
    <!-- What the tool exerts on the JR3, in the sensor frame (armd flips the sign and
         applies the JR3's offsets and handedness in its simulated sensor chain). -->
    <force name="jr3_force" site="jr3"/>
    <torque name="jr3_torque" site="jr3"/>
  </sensor>
</mujoco>
