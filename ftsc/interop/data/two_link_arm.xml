<!-- The planar two-link arm of ftsc.plants.arm as a MuJoCo model: the true plant of the MuJoCo example.

     Point masses m1 = 3 kg and m2 = 2 kg at the ends of links l1 = 0.8 m and l2 = 0.6 m (a tiny inertia
     about each mass), hinges about z, gravity along -y: the nominal model the controller knows.  What the
     controller does not know, and the observer must absorb: joint damping, rotor armature (reflected
     inertia) and the small inertia of the masses; the disturbance torque is applied by the example. -->
<mujoco model="ftsc two-link arm">
  <compiler angle="radian"/>
  <option timestep="1e-4" gravity="0 -9.81 0" integrator="RK4">
    <flag contact="disable"/>
  </option>
  <default>
    <joint type="hinge" axis="0 0 1" damping="0.05" armature="0.01" limited="false"/>
    <geom contype="0" conaffinity="0" rgba="0.3 0.5 0.8 1"/>
  </default>
  <worldbody>
    <body name="link1" pos="0 0 0">
      <joint name="q1"/>
      <inertial pos="0.8 0 0" mass="3" diaginertia="1e-4 1e-4 1e-4"/>
      <geom type="capsule" fromto="0 0 0 0.8 0 0" size="0.02" mass="0"/>
      <body name="link2" pos="0.8 0 0">
        <joint name="q2"/>
        <inertial pos="0.6 0 0" mass="2" diaginertia="1e-4 1e-4 1e-4"/>
        <geom type="capsule" fromto="0 0 0 0.6 0 0" size="0.015" mass="0"/>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor name="tau1" joint="q1" gear="1" ctrllimited="false"/>
    <motor name="tau2" joint="q2" gear="1" ctrllimited="false"/>
  </actuator>
</mujoco>
