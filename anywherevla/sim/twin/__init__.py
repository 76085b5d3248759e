"""The twin: the simulated HermesBot served as hardware, behind the robot's own wire protocols.

Its parts, one module each, are what the real drivers talk to:

- ``motor_controllers``: the authors' two Modbus RTU wheel motor controllers (register map, speed mode,
  the controllers' own command watchdog) on a serial line;
- ``servo_bus``: Feetech STS3215 servos on a pseudo-terminal, speaking the SCServo protocol;
- ``so101_arm``: the SO-101's six servos on that bus with the calibration a LeRobot calibration file holds;
- ``serial_cable``: a cable between two pseudo-terminals that can be pulled out (a link gone);
- ``vlp16_packets``: VLP-16 data packets for a scene that answers ranges along rays.
"""
