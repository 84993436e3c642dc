#!/usr/bin/python3
"""A short muons client in Python (Debian's python3-grpcio): upload a map, plan, print the path.

    /usr/bin/python3 client/python/muons_example.py --server 127.0.0.1:50051 MAP.pcd \
        --start=-17.5,0 --goal=17.5,0 [--preset PS3] [--token TOKEN] \
        [--add-scan SCAN.pcd [--sensor-origin X,Y,Z]] [--remove-box X0,Y0,X1,Y1]   # then a new map version, planned again

The stubs are generated at start from proto/muons/v1/planning.proto with Debian's protoc and
grpc_python_plugin (python3-grpc-tools bundles a protoc too old for proto3 optional fields)."""
import argparse
import math
import os
import subprocess
import sys
import tempfile

import grpc

HERE = os.path.dirname(os.path.abspath(__file__))
PROTO_ROOT = os.path.join(HERE, "..", "..", "proto")


def load_stubs():
    out = tempfile.mkdtemp(prefix="muons-py-")
    args = ["protoc", "-I" + PROTO_ROOT, "-I/usr/include", "--python_out=" + out, "--grpc_out=" + out,
            "--plugin=protoc-gen-grpc=/usr/bin/grpc_python_plugin", os.path.join(PROTO_ROOT, "muons/v1/planning.proto")]
    if subprocess.call(args) != 0:
        sys.exit("cannot compile planning.proto (needs protobuf-compiler and protobuf-compiler-grpc)")
    sys.path.insert(0, out)
    from muons.v1 import planning_pb2, planning_pb2_grpc
    return planning_pb2, planning_pb2_grpc


def xy(text):
    parts = [float(v) for v in text.split(",")]
    if len(parts) not in (2, 3):
        raise argparse.ArgumentTypeError("expected X,Y[,YAW]")
    return parts


def zone(text):
    parts = [float(v) for v in text.split(",")]
    if len(parts) != 3:
        raise argparse.ArgumentTypeError("expected X,Y,R")
    return parts


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("map", help="map file (.pcd, .ply, .las, .xyz or a DEM .tif)")
    ap.add_argument("--vehicle", default="", help="vehicle profile the server knows (default: husky)")
    ap.add_argument("--server", default="127.0.0.1:50051")
    ap.add_argument("--start", type=xy, required=True)
    ap.add_argument("--goal", type=xy, required=True)
    ap.add_argument("--preset", default="PS3")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--token", default=os.environ.get("MUONS_TOKEN"))
    ap.add_argument("--keep-out", type=zone, action="append", default=[],
                    help="X,Y,R: a disc no pose of the path may reach into (repeatable)")
    ap.add_argument("--add-scan", help="after the plan: add this scan (.pcd, .ply, .xyz, .las) as a new map version, plan again")
    ap.add_argument("--sensor-origin", help="X,Y,Z the scan was taken from (clears what its beams passed through)")
    ap.add_argument("--remove-box", help="after the plan: remove X0,Y0,X1,Y1 as a new map version, plan again")
    args = ap.parse_args()

    pb, pb_grpc = load_stubs()
    metadata = [("authorization", "Bearer " + args.token)] if args.token else []
    stub = pb_grpc.PlanningServiceStub(grpc.insecure_channel(args.server))
    formats = {".pcd": pb.MAP_FORMAT_PCD, ".ply": pb.MAP_FORMAT_PLY, ".xyz": pb.MAP_FORMAT_XYZ, ".las": pb.MAP_FORMAT_LAS,
               ".tif": pb.MAP_FORMAT_GEOTIFF, ".tiff": pb.MAP_FORMAT_GEOTIFF}
    ext = os.path.splitext(args.map)[1].lower()
    if ext not in formats:
        sys.exit("unknown map format " + ext)
    if args.add_scan and (os.path.splitext(args.add_scan)[1].lower() not in formats or not os.path.isfile(args.add_scan)):
        sys.exit("--add-scan: %s is not a readable .pcd, .ply, .xyz or .las file" % args.add_scan)

    def upload():
        name = os.path.splitext(os.path.basename(args.map))[0]
        yield pb.UploadMapRequest(header=pb.MapHeader(name=name, format=formats[ext]))
        with open(args.map, "rb") as f:
            while chunk := f.read(1 << 20):
                yield pb.UploadMapRequest(chunk=chunk)

    try:
        info = stub.UploadMap(upload(), metadata=metadata, timeout=600)
        print("uploaded %s: %d points, spacing %.3f m, ingest %.0f ms" % (info.id, info.point_count, info.spacing_m,
                                                                          info.ingest_ms))

        def endpoint(v):
            e = pb.Endpoint(x=v[0], y=v[1])
            if len(v) > 2:
                e.yaw = v[2]
            return e

        # What TA makes of the ground between the endpoints: a 1 m grid, worst over 8 headings.
        box = dict(min_x=min(args.start[0], args.goal[0]) - 5, max_x=max(args.start[0], args.goal[0]) + 5,
                   min_y=min(args.start[1], args.goal[1]) - 5, max_y=max(args.start[1], args.goal[1]) + 5)
        for part in stub.AssessRegion(pb.AssessRegionRequest(map=info.id, resolution=1.0, worst_over_headings=8,
                                                             vehicle_profile=args.vehicle, **box),
                                      metadata=metadata, timeout=600):
            if part.HasField("summary"):
                total = sum(c.count for c in part.summary.cells)
                print("TA around the mission: " + ", ".join("%s %.0f %%" % (c.reason, 100.0 * c.count / total)
                                                            for c in part.summary.cells))

        keep_out = [pb.KeepOutZone(x=x, y=y, radius=r) for x, y, r in args.keep_out]
        resp = stub.Plan(pb.PlanRequest(map=info.id, start=endpoint(args.start), goal=endpoint(args.goal),
                                        preset=args.preset, seed=args.seed, vehicle_profile=args.vehicle,
                                        keep_out=keep_out),
                         metadata=metadata, timeout=600)
        report(pb, args, resp)

        # A live map: the robot's new scan, or a region cleared, as the map's next version.
        if args.add_scan or args.remove_box:
            def update():
                header = pb.MapUpdateHeader(map=info.id, expected_version=info.version)
                if args.remove_box:
                    x0, y0, x1, y1 = (float(v) for v in args.remove_box.split(","))
                    header.remove.add(min_x=x0, min_y=y0, max_x=x1, max_y=y1)
                if args.add_scan:
                    header.add_format = formats[os.path.splitext(args.add_scan)[1].lower()]
                    if args.sensor_origin:
                        x, y, z = (float(v) for v in args.sensor_origin.split(","))
                        header.sensor_origin.CopyFrom(pb.XYZ(x=x, y=y, z=z))
                yield pb.UpdateMapRequest(header=header)
                if args.add_scan:
                    with open(args.add_scan, "rb") as f:
                        while chunk := f.read(1 << 20):
                            yield pb.UpdateMapRequest(chunk=chunk)

            up = stub.UpdateMap(update(), metadata=metadata, timeout=600)
            how = ("redone near the edit: %d points" % up.recomputed_points if up.incremental
                   else "made whole: " + up.rebuilt_whole_because)
            print("updated %s to version %d: %d points (%d removed, %d cleared, %d added), %.0f ms, %s" % (
                up.map.id, up.map.version, up.map.point_count, up.removed_in_regions, up.cleared_by_beams, up.added,
                up.ingest_ms, how))
            resp = stub.Plan(pb.PlanRequest(map=info.id, start=endpoint(args.start), goal=endpoint(args.goal),
                                            preset=args.preset, seed=args.seed, vehicle_profile=args.vehicle,
                                            keep_out=keep_out),
                             metadata=metadata, timeout=600)
            report(pb, args, resp)
    except grpc.RpcError as e:
        sys.exit("rpc failed: %s: %s" % (e.code().name, e.details()))
    return 0 if resp.outcome == pb.PLAN_OUTCOME_SUCCESS else 1


def report(pb, args, resp):
    straight = math.hypot(args.goal[0] - args.start[0], args.goal[1] - args.start[1])
    print("outcome %s on version %d: %.2f m over %d waypoints (excess %.2f m), planned in %.1f ms" % (
        pb.PlanOutcome.Name(resp.outcome), resp.map_version, resp.path_length_m, len(resp.waypoints),
        resp.path_length_m - straight, resp.planning_time_ms))
    if resp.HasField("goal_substitute"):  # the goal failed TA, or no edge could enter it (goal tolerance)
        g = resp.goal_substitute
        print("  ends short of the goal at (%.2f, %.2f), %.2f m from it: %s" % (
            g.x, g.y, math.hypot(g.x - args.goal[0], g.y - args.goal[1]), resp.message))
    if resp.at_capability:  # no path within the vehicle's margin: planned at its capability
        print("  planned at the vehicle's capability, without its margin: %s" % resp.message)
    if resp.HasField("path_terrain"):  # how near the vehicle's limits the path drives
        t = resp.path_terrain
        print("  TA cost along the path: mean %.2f, max %.2f" % (t.mean_ta_cost, t.max_ta_cost))
    if resp.HasField("vehicle"):  # the limits the path keeps: the profile's with the request's overrides
        v = resp.vehicle
        print("  vehicle %.2f x %.2f m: roll %.3f, pitch %.3f..%.3f rad, roughness %.3f m" % (
            v.length, v.width, v.roll_limit, v.pitch_min, v.pitch_max, v.roughness_limit))
    for phase in resp.phases:
        print("  %-7s %7.1f ms  %s" % (phase.name, phase.time_ms, phase.exit))


if __name__ == "__main__":
    sys.exit(main())
