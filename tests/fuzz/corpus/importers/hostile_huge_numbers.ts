#A made-up two-channel problem.
#Two classes, three frames per series.
@problemName Tiny
@timeStamps false
@missing false
@univariate false
@dimensions 2
@equalLength true
@seriesLength 3
@classLabel true up down
@data
1e308,1e999,3:10,20,30:up
3,2,1:30,20,10:down
1.5,2.5,3.5:-1e-3,0,2E2:up
