# One sample of the processed gait reference (thesis chapter 5), streamed by trajectory_player.
# Axes are the thesis/Delp axes (x forward, y up, z to the subject's right); angles are
# anticlockwise about +z. Names travel with the values: index arrays by their names.

std_msgs/Header header           # stamp: simulation time of this sample; frame_id: "world"

string[] coordinate_names        # the plant's generalised coordinates (root_x, root_y, body_angle, ...)
float64[] position               # q_ref: root x, y [m] (upper-body centre of mass), segment angles [rad]
float64[] velocity               # dq_ref/dt [m/s, rad/s]
float64[] acceleration           # d2q_ref/dt2 [m/s^2, rad/s^2]

string[] joint_names             # lumbar, r_hip, r_knee, r_ankle, r_toe, l_hip, ...
float64[] joint_angles           # [rad], hip/knee flexion, ankle dorsiflexion, toe extension, lumbar flexion positive
float64[] joint_moments          # reference (gait-lab) joint moments [N m], same sign as joint_angles; empty if none
float64[] joint_moment_sd        # one standard deviation of joint_moments [N m]; empty if none

string[] foot_names              # feet with measured ground reactions ("r_foot", "l_foot"); empty if none
float64[] grf_force_x            # measured ground reaction force on each foot, forward [N]
float64[] grf_force_y            # measured ground reaction force on each foot, up [N]
float64[] grf_cop_x              # centre of pressure on the floor, forward [m]
float64[] grf_free_moment        # free moment about +z at the centre of pressure [N m]

string[] contact_segment_names   # segments the contact model's springs hang from (r_foot, r_toe, l_foot, l_toe)
float64[] contact_force_x        # the contact model's ground force on each along this reference, forward [N]
float64[] contact_force_y        # the same, up [N]; every force acts at its foot's ankle
float64[] contact_moment         # its generalised force on the segment's angle [N m]: the moment of the segment's
                                 # own load about its proximal joint (ankle, toe joint), for a foot plus
                                 # (toe joint - ankle) x its toe's force

float64 gait_phase               # position in the gait cycle, 0 at right heel strike, [0, 1)
uint32 cycle_index               # which repetition of the cycle this sample belongs to, from 0
