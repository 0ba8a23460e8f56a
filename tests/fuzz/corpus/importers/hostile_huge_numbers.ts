@problemName Huge
@timeStamps false
@univariate false
@dimensions 2
@seriesLength 2
@classLabel true up
@data
1e308,-1e308:1e999,0:up
