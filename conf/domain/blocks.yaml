# The letter task of the paper (the default): the layout, sim, faults and knowledge groups
# apply; this section is not recorded (a blocks run's recording is as it was before domains).
name: blocks
