#!/usr/bin/python3
"""A client that knows nothing but gRPC server reflection, the way grpcurl works: it lists the
services, fetches their descriptors from the server, and calls methods with JSON.

Usage: reflection_client_test.py PATH/TO/muons-server
Only the reflection protocol itself is compiled locally (from Debian's grpc-proto)."""
import os
import shutil
import struct
import subprocess
import sys
import tempfile
import time
import unittest
import base64

import grpc
from google.protobuf import descriptor_pb2, descriptor_pool, json_format, message_factory
from grpc_tools import protoc

SERVER = sys.argv.pop(1) if len(sys.argv) > 1 else "build/server/muons-server"
GRPC_PROTO = "/usr/share/grpc-proto/grpc/reflection/v1alpha/reflection.proto"


def load_reflection_stubs(workdir):
    # Compiled under a top-level name so it does not shadow the installed grpc package.
    shutil.copy(GRPC_PROTO, os.path.join(workdir, "reflection.proto"))
    if protoc.main(["protoc", "-I" + workdir, "--python_out=" + workdir, "--grpc_python_out=" + workdir,
                    os.path.join(workdir, "reflection.proto")]) != 0:
        raise RuntimeError("protoc failed on reflection.proto")
    sys.path.insert(0, workdir)
    import reflection_pb2, reflection_pb2_grpc  # noqa: E402
    return reflection_pb2, reflection_pb2_grpc


class ReflectionClient:
    def __init__(self, channel, stubs, token=None):
        self.pb2, pb2_grpc = stubs
        self.channel = channel
        self.stub = pb2_grpc.ServerReflectionStub(channel)
        self.metadata = [("authorization", "Bearer " + token)] if token else []
        self.pool = descriptor_pool.DescriptorPool()
        self.factory = message_factory.MessageFactory(self.pool)
        self.files = {}

    def ask(self, **request):
        req = self.pb2.ServerReflectionRequest(**request)
        resp = next(iter(self.stub.ServerReflectionInfo(iter([req]), metadata=self.metadata)))
        if resp.HasField("error_response"):
            raise LookupError(resp.error_response.error_message)
        return resp

    def services(self):
        return [s.name for s in self.ask(list_services="").list_services_response.service]

    def file_for(self, symbol):
        """Fetches the file defining `symbol` and its dependencies into the local pool."""
        resp = self.ask(file_containing_symbol=symbol)
        protos = [descriptor_pb2.FileDescriptorProto.FromString(b)
                  for b in resp.file_descriptor_response.file_descriptor_proto]
        by_name = {p.name: p for p in protos}

        def add(p):
            if p.name in self.files:
                return
            for dep in p.dependency:
                if dep in by_name:
                    add(by_name[dep])
            self.pool.Add(p)
            self.files[p.name] = p

        for p in protos:
            add(p)
        return protos[0]

    def method(self, full_name):
        service, name = full_name.split("/")
        self.file_for(service)
        m = self.pool.FindServiceByName(service).methods_by_name[name]
        return (m, self.factory.GetPrototype(m.input_type), self.factory.GetPrototype(m.output_type))

    def call(self, full_name, *json_requests):
        m, req_cls, resp_cls = self.method(full_name)
        path = "/" + full_name
        requests = [json_format.Parse(j, req_cls()) for j in json_requests]
        kwargs = dict(request_serializer=lambda r: r.SerializeToString(), response_deserializer=resp_cls.FromString)
        if m.client_streaming:
            resp = self.channel.stream_unary(path, **kwargs)(iter(requests), metadata=self.metadata, timeout=60)
        else:
            resp = self.channel.unary_unary(path, **kwargs)(requests[0], metadata=self.metadata, timeout=60)
        return json_format.MessageToDict(resp)


class Server:
    def __init__(self, workdir, *extra):
        self.data = tempfile.mkdtemp(dir=workdir)
        port_file = self.data + ".port"
        self.proc = subprocess.Popen([SERVER, "--listen", "127.0.0.1:0", "--data-dir", self.data,
                                      "--port-file", port_file, "--metrics-listen", "off", *extra],
                                     stderr=subprocess.DEVNULL)
        for _ in range(1000):
            if os.path.exists(port_file):
                with open(port_file) as f:
                    self.port = int(f.read().split()[0])
                return
            if self.proc.poll() is not None:
                raise RuntimeError("muons-server exited at start")
            time.sleep(0.01)
        self.stop()
        raise RuntimeError("muons-server did not start")

    def stop(self):
        self.proc.terminate()
        try:
            self.proc.wait(timeout=15)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()


def flat_map_xyz(size=20.0, step=0.1):
    n = int(size / step) + 1
    pts = [(-size / 2 + i * step, -size / 2 + j * step, 0.05 * (-size / 2 + i * step)) for j in range(n) for i in range(n)]
    return b"".join(struct.pack("<fff", *p) for p in pts)


class ReflectionOnlyClient(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.workdir = tempfile.mkdtemp(prefix="muons-refl-")
        cls.stubs = load_reflection_stubs(cls.workdir)

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.workdir, ignore_errors=True)

    def setUp(self):
        self.server = Server(self.workdir)
        self.channel = grpc.insecure_channel("127.0.0.1:%d" % self.server.port)
        self.client = ReflectionClient(self.channel, self.stubs)

    def tearDown(self):
        self.channel.close()
        self.server.stop()

    def test_list(self):
        services = self.client.services()
        for name in ("muons.v1.PlanningService", "grpc.health.v1.Health",
                     "grpc.reflection.v1alpha.ServerReflection", "grpc.reflection.v1.ServerReflection"):
            self.assertIn(name, services)

    def test_describe_shows_every_service_with_its_documentation(self):
        f = self.client.file_for("muons.v1.PlanningService")
        self.assertEqual(f.package, "muons.v1")
        methods = [m.name for m in f.service[0].method]
        self.assertEqual(methods, ["UploadMap", "ListMaps", "GetMap", "DeleteMap", "UpdateMap", "Plan", "PlanStream",
                                   "AssessTerrain", "AssessRegion", "ListParameterSets", "PutVehicleProfile",
                                   "ListVehicleProfiles", "DeleteVehicleProfile"])
        comments = " ".join(loc.leading_comments for loc in f.source_code_info.location)
        self.assertIn("Random seed: the same request with the same seed gives the same path", comments)
        self.assertIn("Uploads a point-cloud map", comments)
        health = self.client.file_for("grpc.health.v1.Health")
        self.assertEqual(health.service[0].name, "Health")
        # Every message, field and enum value of the API carries a comment.
        documented = {tuple(loc.path) for loc in f.source_code_info.location
                      if loc.leading_comments.strip() or loc.trailing_comments.strip()}
        for i, msg in enumerate(f.message_type):
            self.assertIn((4, i), documented, msg.name)
            for j, field in enumerate(msg.field):
                self.assertIn((4, i, 2, j), documented, msg.name + "." + field.name)
        for i, enum in enumerate(f.enum_type):
            self.assertIn((5, i), documented, enum.name)
            for j, value in enumerate(enum.value):
                self.assertIn((5, i, 2, j), documented, value.name)

    def test_call_with_json(self):
        health = self.client.call("grpc.health.v1.Health/Check", "{}")
        self.assertEqual(health["status"], "SERVING")
        sets = self.client.call("muons.v1.PlanningService/ListParameterSets", "{}")
        self.assertEqual(len(sets["sets"]), 21)
        self.assertEqual(sets["sets"][2]["name"], "PS3")
        chunk = base64.b64encode(flat_map_xyz()).decode()
        info = self.client.call("muons.v1.PlanningService/UploadMap",
                                '{"header": {"name": "refl", "format": "MAP_FORMAT_XYZ"}}',
                                '{"chunk": "%s"}' % chunk)
        self.assertEqual(info["pointCount"], "40401")
        plan = self.client.call("muons.v1.PlanningService/Plan",
                                '{"map": "refl", "start": {"x": -8, "y": 1}, "goal": {"x": 8, "y": -1},'
                                ' "preset": "PS3", "seed": "3"}')
        self.assertEqual(plan["outcome"], "PLAN_OUTCOME_SUCCESS")
        self.assertGreaterEqual(len(plan["waypoints"]), 2)
        # The README's grpcurl update: a box removed, as version 2; plans name either version.
        up = self.client.call("muons.v1.PlanningService/UpdateMap",
                              '{"header": {"map": "refl", "remove": [{"min_x": 0, "min_y": -10, "max_x": 2, "max_y": 10}]}}')
        self.assertEqual(up["map"]["version"], "2")
        self.assertGreater(int(up["removedInRegions"]), 0)
        self.assertEqual(int(up["map"]["pointCount"]), 40401 - int(up["removedInRegions"]))
        old = self.client.call("muons.v1.PlanningService/Plan",
                               '{"map": "refl@1", "start": {"x": -8, "y": 1}, "goal": {"x": 8, "y": -1},'
                               ' "preset": "PS3", "seed": "3"}')
        self.assertEqual(old["mapVersion"], "1")
        self.assertEqual(old["waypoints"], plan["waypoints"])
        with self.assertRaises(grpc.RpcError) as err:
            self.client.call("muons.v1.PlanningService/Plan", '{"map": "refl", "start": {}, "goal": {}, "preset": "PS0"}')
        self.assertEqual(err.exception.code(), grpc.StatusCode.INVALID_ARGUMENT)


class ReflectionNeedsTheToken(unittest.TestCase):
    def test_token(self):
        workdir = tempfile.mkdtemp(prefix="muons-refl-")
        try:
            stubs = load_reflection_stubs(workdir)
            token = os.path.join(workdir, "token")
            with open(token, "w") as f:
                f.write("abc123\n")
            server = Server(workdir, "--auth-token-file", token)
            try:
                channel = grpc.insecure_channel("127.0.0.1:%d" % server.port)
                with self.assertRaises(grpc.RpcError) as err:
                    ReflectionClient(channel, stubs).services()
                self.assertEqual(err.exception.code(), grpc.StatusCode.UNAUTHENTICATED)
                self.assertIn("muons.v1.PlanningService", ReflectionClient(channel, stubs, "abc123").services())
                channel.close()
            finally:
                server.stop()
        finally:
            shutil.rmtree(workdir, ignore_errors=True)


if __name__ == "__main__":
    unittest.main(verbosity=2)
