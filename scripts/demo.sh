#!/usr/bin/env bash
# make demo: start vantaged on a temp data dir (embedded SQLite), upload the
# Delft LoD1 city model and the AHN3 LiDAR it was built from
# (../shared/data/ahn3-delft), run a `repair` job with live progress: find
# where the model disagrees with the LiDAR and plan one collision-free nadir
# flight over those regions only; then a three-drone fleet route and a
# two-drone `reconstruct` of a 3D BAG block (oblique views around LoD2
# buildings, compared with the conventional patterns). Writes the missions,
# views, ROI GeoJSON and the repair job's preview PNG into ./out/ and
# stops the server.
set -euo pipefail
BUILD="${1:-build}"
VANTAGED="$BUILD/server/vantaged"
VANTAGE="$BUILD/clients/cli/vantage"
ROOT="$(cd "$(dirname "$0")/.." && pwd)"
SHARED="$ROOT/../shared/data"
DATA="$(mktemp -d -t vantage-demo-XXXXXX)"
PORT_FILE="$DATA/port"
HTTP_PORT_FILE="$DATA/http.port"
mkdir -p out

# The REST face too, so the dashboard (served at / when it was built) can
# follow the jobs while the demo runs.
"$VANTAGED" --listen 127.0.0.1:0 --port-file "$PORT_FILE" --data-dir "$DATA/data" \
  --http-listen 127.0.0.1:0 --http-port-file "$HTTP_PORT_FILE" \
  --workers 2 --log-level warn 2> "$DATA/vantaged.log" &
PID=$!
cleanup() {
  kill -TERM "$PID" 2>/dev/null || true
  wait "$PID" 2>/dev/null || true
  rm -rf "$DATA"
}
trap cleanup EXIT
for _ in $(seq 100); do [ -s "$PORT_FILE" ] && break; sleep 0.05; done
export VANTAGE_SERVER="127.0.0.1:$(cat "$PORT_FILE")"
"$VANTAGE" health > /dev/null

echo "== vantaged serving on $VANTAGE_SERVER (data dir $DATA/data)"
echo "== dashboard and REST API on http://127.0.0.1:$(cat "$HTTP_PORT_FILE")/ while the demo runs"
echo "== upload: Delft city model (CityJSON, 160 LoD1 buildings) and AHN3 LiDAR (LAS, 99,005 points)"
CITY=$("$VANTAGE" scene upload --kind city-model --crs EPSG:7415 --name delft-lod1 \
  "$SHARED/ahn3-delft/delft_lod1.city.json" | tee /dev/stderr | tail -n 1)
CLOUD=$("$VANTAGE" scene upload --kind point-cloud --crs EPSG:28992 --name ahn3-crop \
  "$SHARED/ahn3-delft/ahn3_crop_84880_447480_100m.las" | tee /dev/stderr | tail -n 1)

echo "== repair job: model-vs-LiDAR errors -> nadir networks -> visibility -> route -> obstacle avoidance"
JOB=$("$VANTAGE" job submit --type repair --scene "$CITY" --scene "$CLOUD" --set seed=1 | tail -n 1)
"$VANTAGE" job watch "$JOB"

echo "== result"
"$VANTAGE" job get "$JOB"
"$VANTAGE" mission get "$JOB" | awk "NR <= 6"
echo "   ..."
"$VANTAGE" mission export "$JOB" --format json --out-dir out
"$VANTAGE" mission export "$JOB" --format csv --out-dir out
"$VANTAGE" mission export "$JOB" --format qgc-plan --out-dir out
"$VANTAGE" mission export "$JOB" --format kml --out-dir out
"$VANTAGE" job artifact "$JOB" rois.geojson -o "out/$JOB-rois.geojson"
echo "== preview: the plan a work order gets (footprints, ROIs, viewpoints, route, scale bar, north arrow)"
"$VANTAGE" mission preview "$JOB" --out "out/$JOB-preview.png"

echo "== fleet route: the Delft roof waypoints with 3 drones from 2 sites, a battery range each, makespan minimised"
WP=$("$VANTAGE" scene upload --kind waypoints --crs EPSG:7415 --name delft-roofs \
  "$ROOT/data/demo/delft_roof_waypoints.csv" | tail -n 1)
FLEET=$("$VANTAGE" job submit --type route --scene "$WP" --set uav_count=3 --set objective=min_max \
  --set "takeoff=84900,447500,0;85100,447400,0;84900,447500,0" --set range_m=450,400,450 \
  --set time_budget_s=5 --set seed=1 | tail -n 1)
"$VANTAGE" job watch "$FLEET"
"$VANTAGE" job get "$FLEET"
"$VANTAGE" mission export "$FLEET" --uav all --format qgc-plan --out-dir out
"$VANTAGE" mission export "$FLEET" --uav all --format litchi-csv --out-dir out
echo "== reconstruct: the fewest oblique views for a complete, precise model of a 3D BAG block (10 LoD2 buildings), 2 drones"
BAG=$("$VANTAGE" scene upload --kind city-model --crs EPSG:7415 --name 3dbag-block \
  "$SHARED/lod2/multi_lod_3dbag.city.json" | tail -n 1)
REC=$("$VANTAGE" job submit --type reconstruct --scene "$BAG" --set gsd_m=0.008 --set uav_count=2 \
  --set time_budget_s=3 --set seed=1 | tail -n 1)
"$VANTAGE" job watch "$REC"
"$VANTAGE" job get "$REC"
"$VANTAGE" mission export "$REC" --uav all --format dji-wpml --out-dir out
"$VANTAGE" job artifact "$REC" views.json -o "out/$REC-views.json"
echo "== done: missions (vantage JSON/CSV, QGroundControl .plan, KML, Litchi CSV, DJI WPML), ROIs and out/$JOB-preview.png in ./out/"
