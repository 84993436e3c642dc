#pragma once
// A client-streaming upload as the service takes it: the header message first, then the bytes
// in chunks. For UploadMap and UpdateMap alike (both requests have a header and a chunk field).
#include <grpcpp/grpcpp.h>

#include <string>

namespace muons::test {

// Writes header, then bytes in pieces of `chunk`; stops early when the server has already
// answered (a refused header), then closes the stream and returns the server's status.
template <class Request>
grpc::Status write_chunked(grpc::ClientWriter<Request>& writer, const Request& header, const std::string& bytes,
                           std::size_t chunk = 1 << 20) {
  if (writer.Write(header))
    for (std::size_t off = 0; off < bytes.size(); off += chunk) {
      Request piece;
      piece.set_chunk(bytes.substr(off, chunk));
      if (!writer.Write(piece)) break;
    }
  writer.WritesDone();
  return writer.Finish();
}

}  // namespace muons::test
