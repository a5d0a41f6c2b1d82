# What a patient plant (gait_sim_node with parameter patient) let through in one control period
# (fes_gait.patient.plant.PatientReport): the voluntary joint moments after the profile's capacity,
# the amount clipped, the support given and clipped, and the stimulated muscles' state.
# fes_gait reads these back into the run's patient record (fes_gait.patient.record.PATIENT_RECORD).

std_msgs/Header header           # stamp: the PlantState the period starts from (the command it answers)

string profile                   # the profile's source (name or file)
string[] joint_names             # lumbar, r_hip, ... (fes_gait.model.joints.JOINTS)
float64[] voluntary_moments      # [N m] applied to the plant, within the capacity
float64[] clipped_moments        # [N m] demanded (lagged where limited) minus applied
float64[] capacity_lower         # [N m] the profile's voluntary limits, -inf = unlimited
float64[] capacity_upper         # [N m] +inf = unlimited

string[] residual_names          # root_fx, root_fy, root_mz
float64[] residuals              # applied support [N, N, N m] (what a walker carries)
float64[] clipped_residuals      # demanded minus applied

string[] stimulated_names        # the profile's stimulable muscles
float64[] stimulation_excitation # after delay and fatigue
float64[] fitness                # 1 = fresh
float64[] charge_uc              # per pulse phase, as delivered this period [uC]
float64[] frequency_hz           # [Hz]

float64[] orthosis_moments       # [N m] the profile's orthosis's passive joint moments applied (joint_names order)
bool fell                        # the patient fell in this period: the run ends with this report
float64 fall_time                # [s] when (the upper body's centre of mass below fall_height); 0 if not fell
