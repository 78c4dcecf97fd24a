output_speed_rpm: 750
mean_torque_Nm: 150
dynamic_torque_Nm: 10
clutch: locked
