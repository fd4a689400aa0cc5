# An example ward at 5 cm a cell, in ROS's map_server format: a 2.4 m
# corridor along the bottom (y < 2.5 m), a 0.8 m door at x = 5.6…6.4 m,
# and a room above it with a bed (x 8.5…10.5, y 5.0…5.9) and a table
# (x 2.0…3.0, y 5.5…6.3). The map frame's origin is the outer walls'
# lower-left corner.
image: ward.pgm
resolution: 0.05
origin: [0.0, 0.0, 0.0]
negate: 0
occupied_thresh: 0.65
free_thresh: 0.196
