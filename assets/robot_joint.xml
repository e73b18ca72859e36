<!--
  One revolute joint of a robot arm: paper eq. 28-29 with the values of Section 6.
  J x'' = u - f_c sign(x') - f_v x'.   mjilc.MujocoJoint loads this file and writes J, f_c, f_v and the
  timestep into the model (through MjSpec) so the same file serves any parameters; the values below are
  the paper's, written literally so the file is also a complete model on its own.
-->
<mujoco model="robot_joint">
  <compiler angle="radian" autolimits="true"/>

  <!-- timestep: 0.1 ms = T/100 at the paper's T = 10 ms; MuJoCo's error against the exact plant is first
       order in it (about 0.7 timestep in the noisy closed loop), so 1e-4 s keeps it below 1e-4 rad.
       gravity off: the paper's arm (eq. 28) has no gravity term.
       implicitfast: the viscous damping is integrated implicitly (stable for any f_v and timestep). -->
  <option timestep="1e-4" gravity="0 0 0" integrator="implicitfast">
    <!-- no geoms collide; contacts off makes that explicit and skips collision detection. -->
    <flag contact="disable"/>
  </option>

  <worldbody>
    <body name="arm">
      <!-- inertia about the hinge axis (z) is J = 0.0094 kg m^2; the centre of mass is on the axis. -->
      <inertial pos="0 0 0" mass="1" diaginertia="0.0094 0.0094 0.0094"/>
      <!-- frictionloss = f_c [N m], damping = f_v [N m s/rad].
           MuJoCo's frictionloss is a soft constraint and by default the joint creeps under torques below
           f_c (about 0.011 rad/s at u = 0.1 N m). Ideal Coulomb stick-slip needs the constraint as stiff
           and as undamped-by-softness as the solver allows:
           solreffriction="2e-4 1": time constant 2 timesteps (the smallest MuJoCo accepts; refsafe clamps
             anything smaller up to 2 timesteps), critically damped; MujocoJoint rewrites it to
             2 x timestep whenever the timestep changes.
           solimpfriction="0.9999 0.9999 0.001 0.5 2": impedance d = 0.9999 everywhere, so the constraint
             violation that produces creep is (1 - d)/d = 1e-4 of the default's; creep falls to ~1e-6 rad/s. -->
      <joint name="joint" type="hinge" axis="0 0 1" frictionloss="0.2" damping="0.01"
             solreffriction="2e-4 1" solimpfriction="0.9999 0.9999 0.001 0.5 2"/>
    </body>
  </worldbody>

  <actuator>
    <!-- the joint torque u [N m]: gear 1, no control or force limits. -->
    <motor name="motor" joint="joint" gear="1" ctrllimited="false" forcelimited="false"/>
  </actuator>
</mujoco>
