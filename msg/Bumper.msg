# Contact state of the two bumpers (thesis 4.2.3): true while that bumper touches an obstacle.
Header header
bool front
bool rear
