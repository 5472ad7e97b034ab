# The files every layer shares (proto/io).
coevo_add_test(coevo_io_tests SOURCES io/history_csv_test.cc io/message_file_test.cc LIBS coevo_io)
