// gRPC answers a request whose bytes do not parse as its message before any handler runs: with
// UNIMPLEMENTED and no message for the callback-API methods, INTERNAL and no message for the
// synchronous ones (gRPC 1.51). This interceptor makes both INVALID_ARGUMENT with a message that
// names the method, as a bad value in a well-formed request is answered (docs/SERVICE.md,
// "Errors"). It changes nothing else: a request that parses is never touched.
#pragma once

#include <memory>

#include <grpcpp/support/server_interceptor.h>

namespace coevo::api {

std::unique_ptr<grpc::experimental::ServerInterceptorFactoryInterface> UndecodableRequestInterceptor();

}  // namespace coevo::api
