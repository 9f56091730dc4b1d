
5
delftcityjson"	EPSG:7415*delft.city.json2up-1